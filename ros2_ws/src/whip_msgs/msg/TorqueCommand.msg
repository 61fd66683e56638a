# Joint torques answering one sensor_msgs/JointState.
# header.stamp is the stamp of the joint state this command answers; movement_id is the
# Movement.movement_id of the movement the controller follows (the plant checks it).
std_msgs/Header header
uint32 movement_id
string[] name         # joint names, in the order of effort
float64[] effort      # N m
uint32 tag            # keyed digest of stamp, movement_id and effort (whip_common.system_key)
