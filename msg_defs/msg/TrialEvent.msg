# Something that happened in a trial: published on /experiment/events by the world and the
# orchestrator.

uint8 TRIAL_STARTED=0
uint8 TARGET_REACHED=1      # the D-robot touched the T-robot: success
uint8 TIMEOUT=2             # the sim-time limit passed: failure
uint8 ROBOT_UNRESPONSIVE=3  # a robot missed the tick barrier past the wall-clock timeout
uint8 ROBOT_EXITED=4        # a robot process ended before the trial did
uint8 TRIAL_ABORTED=5       # the trial was stopped from outside (Ctrl-C, error)

# stamp: sim time when it happened
std_msgs/Header header
uint8 kind                    # one of the constants above
uint32 tick
int32 robot_id                # the robot concerned, -1 if none
string detail                 # human-readable detail
