//! Importers (and matching writers) for the HumanML3D dataset's files:
//! `new_joints/*.npy` (float32 (T, 22, 3), y up), `new_joint_vecs/*.npy` (T, 263),
//! `texts/*.txt` (`caption#tokens#start#end` lines), `Mean.npy`/`Std.npy`, and the
//! split lists `train.txt`/`val.txt`; plus [`load_dataset`], which loads a whole
//! HumanML3D directory into a [`MotionTextDataset`].

use std::path::{Path, PathBuf};

use crate::coords::{humanml3d_to_rep103, rep103_to_humanml3d};
use crate::dataset::{Caption, MotionText, MotionTextDataset};
use crate::error::{Error, Result};
use crate::features::{FEATURE_DIM, FeatureStats, Features};
use crate::motion::Motion;
use crate::npy::{NpyArray, write_atomic};
use crate::skeleton::{FPS, NUM_JOINTS};

/// Reads a `new_joints/*.npy` file (float32 (T, 22, 3), HumanML3D's y-up frame) into a
/// [`Motion`] in the project's frame at 20 fps.
pub fn read_new_joints(path: &Path) -> Result<Motion> {
    let a = NpyArray::read(path)?;
    a.expect_shape(path, &[None, Some(NUM_JOINTS), Some(3)], "(T, 22, 3)")?;
    a.check_finite(path)?;
    new_joints_from_array(&a)
}

/// A motion from a `new_joints` array already read and checked (shape (T, 22, 3), finite).
pub fn new_joints_from_array(a: &NpyArray) -> Result<Motion> {
    let data: Vec<f32> = a
        .data
        .chunks_exact(3)
        .flat_map(|p| humanml3d_to_rep103([p[0], p[1], p[2]]))
        .collect();
    Motion::from_flat(FPS, &data)
}

/// Writes a motion as a HumanML3D `new_joints` file (y up), atomically.
pub fn write_new_joints(path: &Path, motion: &Motion) -> Result<()> {
    let data: Vec<f32> = motion
        .frames
        .iter()
        .flat_map(|f| f.iter().flat_map(|p| rep103_to_humanml3d(*p)))
        .collect();
    NpyArray::new(vec![motion.num_frames(), NUM_JOINTS, 3], data)?.write_atomic(path)
}

/// Reads a `new_joint_vecs/*.npy` file (T, 263).
pub fn read_joint_vecs(path: &Path) -> Result<Features> {
    let a = NpyArray::read(path)?;
    a.expect_shape(path, &[None, Some(FEATURE_DIM)], "(T, 263)")?;
    a.check_finite(path)?;
    Features::from_flat(FPS, a.data)
}

/// Reads a `texts/*.txt` file: one caption per line, `caption#tokens#start#end`, with
/// start and end in seconds (`0.0#0.0` or NaN = the whole motion). Blank lines are
/// skipped.
pub fn read_texts(path: &Path) -> Result<Vec<Caption>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim_end_matches('\r');
        if line.trim().is_empty() {
            continue;
        }
        let err = |reason: String| Error::Text {
            path: path.to_path_buf(),
            line: i + 1,
            reason,
        };
        let parts: Vec<&str> = line.split('#').collect();
        if parts.len() != 4 {
            return Err(err(format!(
                "expected 4 '#'-separated fields (caption#tokens#start#end), found {}",
                parts.len()
            )));
        }
        let time = |s: &str, what: &str| -> Result<f32> {
            let v: f32 = s
                .trim()
                .parse()
                .map_err(|_| err(format!("{what} time {s:?} is not a number")))?;
            Ok(if v.is_nan() { 0.0 } else { v })
        };
        let start_s = time(parts[2], "start")?;
        let end_s = time(parts[3], "end")?;
        if parts[0].trim().is_empty() {
            return Err(err("empty caption".into()));
        }
        out.push(Caption {
            text: parts[0].trim().to_string(),
            tokens: parts[1].trim().to_string(),
            start_s,
            end_s,
        });
    }
    if out.is_empty() {
        return Err(Error::Text {
            path: path.to_path_buf(),
            line: 0,
            reason: "no captions".into(),
        });
    }
    Ok(out)
}

/// Writes captions in HumanML3D's text format, atomically.
pub fn write_texts(path: &Path, captions: &[Caption]) -> Result<()> {
    let mut s = String::new();
    for c in captions {
        let clean = c.text.replace(['#', '\n'], " ");
        s.push_str(&format!(
            "{}#{}#{:.1}#{:.1}\n",
            clean, c.tokens, c.start_s, c.end_s
        ));
    }
    write_atomic(path, s.as_bytes())
}

/// Reads a split list (`train.txt`, `val.txt`, `test.txt`): one motion name per line.
pub fn read_split(path: &Path) -> Result<Vec<String>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    Ok(text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .map(String::from)
        .collect())
}

/// Options of [`load_dataset`].
#[derive(Debug, Clone)]
pub struct LoadOptions {
    /// Skip motions shorter than this many frames (T2M uses 40).
    pub min_frames: usize,
    /// Skip motions with this many frames or more (T2M uses 200).
    pub max_frames: usize,
    /// Load at most this many items per split (for quick runs).
    pub max_items: Option<usize>,
    /// Also read `new_joint_vecs` (otherwise features are computed when needed).
    pub with_features: bool,
    /// Name of the validation split file.
    pub validation_split: String,
}

impl Default for LoadOptions {
    fn default() -> Self {
        Self {
            min_frames: 40,
            max_frames: 200,
            max_items: None,
            with_features: true,
            validation_split: "val.txt".into(),
        }
    }
}

/// A loaded HumanML3D directory.
#[derive(Debug, Clone)]
pub struct Humanml3d {
    /// Motions with captions, train and validation split.
    pub dataset: MotionTextDataset,
    /// `Mean.npy` and `Std.npy`, when present.
    pub stats: Option<FeatureStats>,
    /// Names skipped for their length.
    pub skipped: Vec<String>,
}

/// Loads a HumanML3D directory (`new_joints/`, `new_joint_vecs/`, `texts/`,
/// `train.txt`, `val.txt`, optional `Mean.npy`/`Std.npy`) into a dataset. Motions whose
/// length falls outside the options' range are skipped, as T2M does; missing or broken
/// files are errors naming the file.
pub fn load_dataset(root: &Path, opts: &LoadOptions) -> Result<Humanml3d> {
    if !root.is_dir() {
        return Err(Error::Dataset {
            path: root.to_path_buf(),
            reason: "not a directory (expected a HumanML3D directory with new_joints/, texts/, train.txt, val.txt)".into(),
        });
    }
    let mut skipped = Vec::new();
    let mut load_split = |file: &str| -> Result<Vec<MotionText>> {
        let names = read_split(&root.join(file))?;
        let mut items = Vec::new();
        for name in names {
            if opts.max_items.is_some_and(|m| items.len() >= m) {
                break;
            }
            let motion = read_new_joints(&root.join("new_joints").join(format!("{name}.npy")))?;
            if motion.num_frames() < opts.min_frames || motion.num_frames() >= opts.max_frames {
                skipped.push(name);
                continue;
            }
            let features = if opts.with_features {
                let p = root.join("new_joint_vecs").join(format!("{name}.npy"));
                let f = read_joint_vecs(&p)?;
                if f.num_frames() + 1 != motion.num_frames()
                    && f.num_frames() != motion.num_frames()
                {
                    return Err(Error::Dataset {
                        path: p,
                        reason: format!(
                            "{} feature frames do not match {} joint frames",
                            f.num_frames(),
                            motion.num_frames()
                        ),
                    });
                }
                Some(f)
            } else {
                None
            };
            let captions = read_texts(&root.join("texts").join(format!("{name}.txt")))?;
            items.push(MotionText {
                name,
                motion,
                features,
                captions,
            });
        }
        Ok(items)
    };
    let train = load_split("train.txt")?;
    let validation = load_split(&opts.validation_split)?;
    let (mean, std): (PathBuf, PathBuf) = (root.join("Mean.npy"), root.join("Std.npy"));
    let stats = if mean.exists() && std.exists() {
        Some(FeatureStats::load(&mean, &std)?)
    } else {
        None
    };
    Ok(Humanml3d {
        dataset: MotionTextDataset { train, validation },
        stats,
        skipped,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::skeleton::Skeleton;
    use nalgebra::Vector3;

    pub(crate) fn temp_dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("human_motion-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// A skeleton in its rest pose gliding forward 5 cm per frame at 20 fps.
    pub(crate) fn walking(n: usize) -> Motion {
        let s = Skeleton::default();
        let frames = (0..n)
            .map(|t| {
                s.rest_pose(Vector3::new(0.05 * t as f64, 0.0, 0.94))
                    .map(|p| [p.x as f32, p.y as f32, p.z as f32])
            })
            .collect();
        Motion::new(20.0, frames).unwrap()
    }

    #[test]
    fn new_joints_are_converted_to_z_up() {
        let d = temp_dir("joints");
        let m = walking(50);
        let p = d.join("000001.npy");
        write_new_joints(&p, &m).unwrap();
        // On disk it is y up: the pelvis height is the second coordinate.
        let raw = NpyArray::read(&p).unwrap();
        assert!((raw.data[1] - 0.94).abs() < 1e-6 && raw.data[2].abs() < 1e-6);
        assert_eq!(read_new_joints(&p).unwrap(), m);
    }

    #[test]
    fn broken_files_are_named_errors() {
        let d = temp_dir("broken");
        let p = d.join("bad.npy");
        NpyArray::new(vec![5, 21, 3], vec![0.0; 315])
            .unwrap()
            .write(&p)
            .unwrap();
        let e = read_new_joints(&p).unwrap_err();
        assert!(
            matches!(e, Error::Shape { .. }) && e.to_string().contains("bad.npy"),
            "{e}"
        );
        let mut data = vec![0.0; 5 * 66];
        data[100] = f32::NAN;
        NpyArray::new(vec![5, 22, 3], data)
            .unwrap()
            .write(&p)
            .unwrap();
        assert!(matches!(
            read_new_joints(&p),
            Err(Error::NonFinite { index: 100, .. })
        ));
        let bytes = NpyArray::new(vec![5, 263], vec![0.0; 5 * 263])
            .unwrap()
            .to_bytes();
        std::fs::write(&p, &bytes[..bytes.len() - 100]).unwrap();
        assert!(matches!(read_joint_vecs(&p), Err(Error::Truncated { .. })));
        let t = d.join("bad.txt");
        std::fs::write(
            &t,
            "a person walks#a/DET person/NOUN walk/VERB#0.0#0.0\njust words\n",
        )
        .unwrap();
        match read_texts(&t) {
            Err(Error::Text { line: 2, .. }) => {}
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn loads_a_humanml3d_directory() {
        let d = temp_dir("dataset");
        for sub in ["new_joints", "new_joint_vecs", "texts"] {
            std::fs::create_dir_all(d.join(sub)).unwrap();
        }
        let mut feats = Vec::new();
        for (name, n) in [
            ("000001", 60),
            ("000002", 45),
            ("M000001", 60),
            ("000003", 20),
        ] {
            let m = walking(n);
            write_new_joints(&d.join("new_joints").join(format!("{name}.npy")), &m).unwrap();
            let f = Features::from_motion(&m).unwrap();
            f.save_npy(&d.join("new_joint_vecs").join(format!("{name}.npy")))
                .unwrap();
            feats.push(f);
            write_texts(
                &d.join("texts").join(format!("{name}.txt")),
                &[
                    Caption::whole("a person walks forward."),
                    Caption::whole("someone moves ahead"),
                ],
            )
            .unwrap();
        }
        std::fs::write(d.join("train.txt"), "000001\nM000001\n000003\n").unwrap();
        std::fs::write(d.join("val.txt"), "000002\n").unwrap();
        FeatureStats::compute(&feats)
            .unwrap()
            .save(&d.join("Mean.npy"), &d.join("Std.npy"))
            .unwrap();

        let h = load_dataset(&d, &LoadOptions::default()).unwrap();
        assert_eq!(h.dataset.train.len(), 2);
        assert_eq!(h.dataset.validation.len(), 1);
        assert_eq!(h.skipped, vec!["000003".to_string()]);
        assert!(h.stats.is_some());
        let item = &h.dataset.train[0];
        assert_eq!(item.captions[1].text, "someone moves ahead");
        assert_eq!(item.features.as_ref().unwrap().num_frames(), 59);
        assert!((item.motion.joint(0, 0).z - 0.94).abs() < 1e-6);

        std::fs::remove_file(d.join("texts/000002.txt")).unwrap();
        let e = load_dataset(&d, &LoadOptions::default()).unwrap_err();
        assert!(e.to_string().contains("000002.txt"), "{e}");
    }
}
