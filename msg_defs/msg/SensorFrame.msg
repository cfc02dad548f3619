# Everything one robot senses at the start of a control tick. Published by the world (or a
# hardware driver) on /robot_<id>/sensors once per tick; the robot answers with exactly one
# NavMessage on /swarm/tx and one TwistStamped on /robot_<id>/cmd_vel carrying the same tick.

# stamp: sim time of the tick; frame_id: the robot's base frame (robot_<id>/base_link)
std_msgs/Header header
uint32 tick
uint16 robot_id
float64 proximity_range_max_m   # a reading equal to this means nothing within range (m)
float64[8] proximity_m          # distance to the nearest obstacle along each IR proximity
                                # sensor (m), e-puck order: -17, -46, -90, -152, 152, 90, 46,
                                # 17 degrees from the heading, counter-clockwise positive
IrReception[] receptions        # IR messages received during the last tick, sorted by sender id
