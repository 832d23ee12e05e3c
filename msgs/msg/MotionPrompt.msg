# A motion description for text_to_motion, tagged with the pipeline request it belongs to
# (refine_chat sets request_id; an empty one is given one by text_to_motion).
std_msgs/Header header
string request_id
string prompt
