# Ground truth of one robot, known only to the world (robots have no global position).

uint16 robot_id
uint8 role                       # NavMessage.ROLE_*
geometry_msgs/Pose2D pose        # x, y (m) in the arena frame (origin at its centre), theta (rad)
float64 linear_velocity_mps      # forward speed in the body frame (m/s)
float64 angular_velocity_radps   # yaw rate (rad/s)
bool responsive                  # false once the world stopped waiting for this robot
