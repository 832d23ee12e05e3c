# A human motion clip on the 22-joint HumanML3D skeleton (REP 103: z up, x forward, metres).
# Positions are frame-major: positions[f * joint_names.size() + j] is joint j in frame f.
# request_id: the pipeline request this motion answers (from /motion_prompt); empty when none.
std_msgs/Header header
string request_id
string prompt
float32 fps
uint32 frame_count
string[] joint_names
geometry_msgs/Point[] positions
