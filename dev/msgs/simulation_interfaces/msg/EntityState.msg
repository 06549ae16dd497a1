# An entity's ground truth: pose, and twist and acceleration in header.frame_id.
std_msgs/Header header
geometry_msgs/Pose pose
geometry_msgs/Twist twist
geometry_msgs/Accel acceleration
