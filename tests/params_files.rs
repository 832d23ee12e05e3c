//! Each shipped parameter file (`params/<node>.yaml`) states exactly its node's defaults
//! (`Default` of the node's parameters), so the file a user copies, the node and the README
//! cannot drift apart. The files are read as the nodes read them (`--params-file`).

use std::fmt::Debug;

use wia_runtime::RosArgs;
use wia_runtime::params::{Parameters, load};

fn assert_file_states_the_defaults<P: Parameters + PartialEq + Debug>(node: &str) {
    let path = end_to_end::repo_root().join(format!("params/{node}.yaml"));
    let args = RosArgs {
        params_files: vec![path.clone()],
        ..RosArgs::default()
    };
    let loaded: P = load(node, &format!("/{node}"), &args)
        .unwrap_or_else(|e| panic!("{} does not load: {e}", path.display()));
    assert_eq!(
        loaded,
        P::default(),
        "{} differs from the {node} node's defaults",
        path.display()
    );
}

#[test]
fn every_params_file_states_its_nodes_defaults() {
    assert_file_states_the_defaults::<digit_sim::node::DigitSimParams>("digit_sim");
    assert_file_states_the_defaults::<text_to_motion::node::TextToMotionParams>("text_to_motion");
    assert_file_states_the_defaults::<retarget::node::RetargetParams>("retarget");
    assert_file_states_the_defaults::<trainer::node::TrainerParams>("trainer");
    assert_file_states_the_defaults::<policy_runner::node::PolicyRunnerParams>("policy_runner");
    assert_file_states_the_defaults::<refine_chat::node::RefineChatParams>("refine_chat");
}
