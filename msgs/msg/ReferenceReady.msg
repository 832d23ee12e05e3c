# The retarget node wrote the reference motion of one request: reference_path is the
# .ref.json file (absolute). On failure reference_path is empty and message says why.
std_msgs/Header header
string request_id
string prompt
string reference_path
uint32 frames
float64 ee_error_mean_m
string message
