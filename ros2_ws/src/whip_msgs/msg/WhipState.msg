# Centres of the whip's nodes, node 1 (at the hand) first, in header.frame_id.
std_msgs/Header header
geometry_msgs/Point[] nodes
