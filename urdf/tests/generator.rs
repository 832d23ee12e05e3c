//! The committed `digit.urdf` and `digit_loops.json` are exactly what `examples/gen_digit.rs`
//! writes, so the generator stays the one place the model is edited.

// The example's `main` (which writes the files) is not called here.
#[allow(dead_code)]
#[path = "../examples/gen_digit.rs"]
mod gen_digit;

/// The first line where `generated` and `committed` differ, if any (the files are too long to
/// print whole).
fn first_difference(generated: &str, committed: &str) -> Option<(usize, String, String)> {
    let (mut g, mut c) = (generated.lines(), committed.lines());
    for n in 1.. {
        match (g.next(), c.next()) {
            (None, None) => break,
            (a, b) if a == b => continue,
            (a, b) => {
                let show = |l: Option<&str>| l.unwrap_or("<end of file>").to_string();
                return Some((n, show(a), show(b)));
            }
        }
    }
    // Same lines: only line endings can differ.
    (generated != committed).then(|| (0, "line endings".into(), "line endings".into()))
}

#[test]
fn the_committed_model_files_are_the_generators_output() {
    let g = gen_digit::generate();
    for (file, generated, committed) in [
        ("digit.urdf", &g.urdf, robot_model::DIGIT_URDF),
        (
            "digit_loops.json",
            &g.loops_json,
            robot_model::DIGIT_LOOPS_JSON,
        ),
    ] {
        if let Some((line, ours, theirs)) = first_difference(generated, committed) {
            panic!(
                "{file} differs from the generator's output at line {line}:\n  generated: {ours}\n  committed: {theirs}\n\
                 regenerate with `cargo run -p robot_model --release --example gen_digit`"
            );
        }
    }
}

#[test]
fn the_header_names_no_file_outside_the_repository() {
    let header = robot_model::DIGIT_URDF
        .split("-->")
        .next()
        .expect("a header comment");
    assert!(header.contains("urdf/README.md"), "{header}");
    for outside in ["shared/", "../", ".library"] {
        assert!(!header.contains(outside), "{header}");
    }
}
