# One NavMessage as received by a robot's infrared range-and-bearing board.

NavMessage message
float64 range_m          # measured distance to the sender's centre (m)
float64 bearing_rad      # measured direction of the sender in the receiver's body frame (rad),
                         # counter-clockwise from the heading, in (-pi, pi]
