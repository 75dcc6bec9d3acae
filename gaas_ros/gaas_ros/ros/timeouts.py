"""Every delivery and shutdown timeout of a run, in one place (seconds).

The nodes and the recorder wait for their readers at exit; the launcher's grace periods are derived
from those waits, so that it never kills a process that is still delivering.
"""

LINGER = 0.5             # realtime: a node whose run completed keeps spinning this long before its run report
                         # (lockstep waits for its readers' acknowledgements instead: ros/loop_publisher.py)
DELIVER_TIMEOUT = 30.0   # a stopping node waits at most this long for its readers' acknowledgements (a
                         # recorder working off a backlog after a stall can take longer than ACK_TIMEOUT)
ACK_TIMEOUT = 3.5        # the same after SIGTERM or a second signal (a dead reader never acknowledges): one
                         # FastDDS heartbeat period (3 s) to repair a lost sample
REPORT_WAIT = 1.0        # a leaving node waits at most this long for its run report's readers (ros/run_report.py)
SHUTDOWN_GRACE = 2.0     # the rclpy/DDS teardown after the run report; then the process exits anyway
RECORDER_QUIET = 0.3     # the recorder finalizes once nothing has arrived for this long after its stop
EXIT_MARGIN = 2.5        # the interpreter's own exit after the DDS teardown, with room for a loaded machine
STOP_GRACE = (ACK_TIMEOUT + REPORT_WAIT + SHUTDOWN_GRACE + EXIT_MARGIN, 3.0)   # launcher: after the first
                         # signal (a node waits ACK_TIMEOUT for acknowledgements, REPORT_WAIT for its report's,
                         # then SHUTDOWN_GRACE), then after SIGTERM, before SIGKILL
DELIVER_GRACE = DELIVER_TIMEOUT + STOP_GRACE[0]   # launcher, after SIGINT: a node may wait that long for readers
SETTLE = 0.3             # launcher: between stop stages, reliable writers repair what is still in flight
DRAIN = 1.0              # launcher: the recorder keeps listening this long after the loop nodes exited
EXIT_GRACE = DELIVER_GRACE   # launcher: the planner and interface end by themselves within this after the plant
NAMING_GRACE = 30.0      # plant: a reader DDS unmatched is named once the ROS graph drops its node (the graph
                         # lagged the unmatch by more than 5 s beside 2 CPU burners), or the run ends after this
                         # naming the readers the graph still lists
STACKS_LEAD = 0.5        # a hung teardown or exit prints every stack this long before it is ended (ros/compat/teardown.py)
READY_TIMEOUT = 60.0     # launcher: every process ready (lifecycle active, recorder subscribed) within this
THREAD_JOIN = 5.0        # launcher, observer: a helper thread (output reader, spin thread) ends within this
