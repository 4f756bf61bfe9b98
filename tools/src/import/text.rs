//! The text of an imported scenario and the paths it names (relative to where it is written,
//! so it runs from anywhere). It owns the layout of the file; it must not decide anything.

use std::path::{Component, Path, PathBuf};

use lfd_core::scenario::recording::Hand;

use super::kit::{Take, MARKERS};
use super::scene::FrameMap;
use super::ImportedObject;

/// The sources' paths as the scenario names them.
#[derive(Debug, Clone)]
pub struct Paths {
    pub database: String,
    pub robot: String,
    pub skills: String,
    pub csv: String,
}

/// Everything the text says.
pub struct Spec<'a> {
    pub take: &'a Take,
    pub stem: &'a str,
    pub paths: &'a Paths,
    pub map: &'a FrameMap,
    pub objects: &'a [ImportedObject],
    pub hand: Hand,
    pub target: &'a str,
    pub goal: &'a str,
    pub stop: Option<&'a str>,
}

/// The folder a file is in (`.` for a bare name).
pub fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// A take's file stem.
pub fn stem(path: &Path) -> String {
    path.file_stem()
        .map_or("take".into(), |s| s.to_string_lossy().into_owned())
}

fn absolute(p: &Path) -> anyhow::Result<PathBuf> {
    let abs = if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir()?.join(p)
    };
    // Lexical normalisation: `a/./b/../c` → `a/c` (the file need not exist yet).
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    Ok(out)
}

/// `to` relative to the folder `from`, with `/` separators.
pub fn relative_path(from: &Path, to: &Path) -> anyhow::Result<String> {
    let (from, to) = (absolute(from)?, absolute(to)?);
    let (a, b): (Vec<_>, Vec<_>) = (from.components().collect(), to.components().collect());
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut parts: Vec<String> = vec!["..".into(); a.len() - common];
    parts.extend(
        b[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    Ok(if parts.is_empty() {
        ".".into()
    } else {
        parts.join("/")
    })
}

fn q(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

fn v3(p: [f64; 3]) -> String {
    format!("[{:.4}, {:.4}, {:.4}]", p[0], p[1], p[2])
}

/// The scenario file.
pub fn scenario(s: &Spec<'_>) -> String {
    let mut l: Vec<String> = vec![
        format!(
            "# Imported by `import kit` from {} (KIT Bimanual Manipulation Dataset: see",
            s.paths.csv
        ),
        "# tests/data/kit/README.md for the source and the attribution). The scene is the take's first".into(),
        "# frame; the hand, the tool and the target come from the tracks.".into(),
        format!("name = {}", q(&format!("kit_{}", s.stem.to_lowercase()))),
        format!(
            "description = {}",
            q(&format!(
                "a real human demonstration ({} frames of KIT bimanual mocap, cm)",
                s.take.frames.len()
            ))
        ),
        "seed = 1".into(),
        format!("database = {}", q(&s.paths.database)),
        format!("robot = {}", q(&s.paths.robot)),
        format!("skills = {}", q(&s.paths.skills)),
        String::new(),
        "[camera]".into(),
        "position_m = [1.45, -0.40, 0.45]".into(),
        "look_at_m = [0.70, -0.40, -0.13]".into(),
    ];
    for o in s.objects {
        let p = o.placed.position_m;
        l.push(String::new());
        l.push(format!("# rests on: {}", o.placed.support));
        l.push("[[objects]]".into());
        l.push(format!("id = {}", q(&o.name)));
        l.push(format!("class = {}", q(&o.class)));
        l.push(format!("position_m = {}", v3([p.x, p.y, p.z])));
        if let Some(sz) = o.placed.size_m {
            l.push(format!("size_m = {}", v3(sz)));
        }
    }
    l.extend([
        String::new(),
        "[demo]".into(),
        "source = \"recorded\"".into(),
        format!("csv = {}", q(&s.paths.csv)),
        "units = \"cm\"".into(),
        format!("hand = {}", q(s.hand.name())),
        "centroids = \"markers\"".into(),
        format!("rotate_z_deg = {:.4}", s.map.rotate_z_rad.to_degrees()),
        format!("translate_m = {}", v3(s.map.translate_m)),
        String::new(),
        "[demo.columns]".into(),
    ]);
    for (side, name) in [("R", "Right"), ("L", "Left")] {
        for (m, joint) in MARKERS {
            let group = format!("{side}_{m}");
            if s.take.markers.contains(&group) {
                l.push(format!("{group} = {}", q(&format!("{joint}{name}"))));
            }
        }
    }
    for o in &s.take.objects {
        l.push(format!(
            "{} = {}",
            q(&format!("obj_{o}")),
            q(&format!("obj.{o}"))
        ));
    }
    l.extend([
        String::new(),
        "[task]".into(),
        format!("object = {}", q(s.target)),
        format!("goal_state = {}", q(s.goal)),
    ]);
    if let Some(why) = s.stop {
        l.extend([
            String::new(),
            "[execution]".into(),
            format!("stop_after_inference = {}", q(why)),
        ]);
    }
    l.push(String::new());
    l.join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_walk_up_and_down() {
        let r = relative_path(Path::new("/a/b/c"), Path::new("/a/d/e.toml")).unwrap();
        assert_eq!(r, "../../d/e.toml");
        let r = relative_path(Path::new("/a/./b"), Path::new("/a/b/x.csv")).unwrap();
        assert_eq!(r, "x.csv");
    }
}
