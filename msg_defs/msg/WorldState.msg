# Ground truth of the whole arena after a tick, for the recorder, the referee and the tools.

# stamp: sim time of the tick; frame_id: "arena"
std_msgs/Header header
uint32 tick
RobotState[] robots              # sorted by robot id
IrLink[] links                   # the IR deliveries that produced this tick's sensor frames
