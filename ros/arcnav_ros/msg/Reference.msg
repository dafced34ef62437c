# The committed reference of arcnav_node at one instant (flat outputs of the quadrotor), in
# the world frame W (ENU; header.frame_id, the odometry's frame), published at the
# controller's rate. Track it with a cascaded position/attitude controller.
Header header
geometry_msgs/Point position        # [m]
geometry_msgs/Vector3 velocity      # [m/s]
geometry_msgs/Vector3 acceleration  # [m/s^2]
geometry_msgs/Vector3 jerk          # [m/s^3]
float64 yaw                         # [rad] about W z
float64 yaw_rate                    # [rad/s]
# Why the node is (not) planning: ok, waiting_for_odometry, waiting_for_goal,
# waiting_for_depth, stale_odometry, stale_depth, time_jump, bad_input, planner_error.
# Anything but "ok" means no new plan is committed: the committed stop is being flown.
string status
# The last planning round's status (committed, no_feasible_plan, goal_reached, ...).
string plan_status
# True when the reference is at rest (velocity, acceleration and yaw rate ~ 0).
bool at_rest
