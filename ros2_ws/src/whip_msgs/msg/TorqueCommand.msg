# Joint torques answering one sensor_msgs/JointState.
# header.stamp is the stamp of the joint state this command answers.
std_msgs/Header header
string[] name         # joint names, in the order of effort
float64[] effort      # N m
