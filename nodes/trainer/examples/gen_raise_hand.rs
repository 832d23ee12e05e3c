//! Writes the reference motion of "stand still and raise your right hand" (see
//! `trainer::reference::raise_right_hand`): `cargo run -p trainer --release --example
//! gen_raise_hand -- OUT.ref.json [RAISE_S TOTAL_S]`.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let out = args
        .get(1)
        .ok_or("usage: gen_raise_hand OUT.ref.json [RAISE_S TOTAL_S]")?;
    let raise: f64 = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(2.0);
    let total: f64 = args.get(3).map(|s| s.parse()).transpose()?.unwrap_or(10.0);
    let model = robot_model::RobotModel::digit();
    let r = trainer::reference::raise_right_hand(&model, raise, total)?;
    r.save(std::path::Path::new(out))?;
    println!(
        "{out}: {} frames; {}",
        r.frames.len(),
        r.provenance.notes.join("; ")
    );
    Ok(())
}
