//! Which database class an object's recorded name names. It owns the matching rule and the
//! generic class's name; it must not read tracks or place anything.
//!
//! The rule, for a name of `_`-separated words (`mixing_bowl_green`, `apple_juice_lid`): the
//! name itself when it is a class or an alias of one (`aliases` in the database); otherwise
//! every run of consecutive words that is a class or an alias, and of those the one that ends
//! last (English compounds put the head noun last: an `apple_juice_lid` is a lid), then the
//! longest (`mixing_bowl` before `bowl`). No match: the generic class.

use lfd_core::scenario::objects::ObjectDatabase;

/// The class of an object the database does not know (`scenarios/objects.toml`).
pub const GENERIC: &str = "generic";

/// The class a name or word run names directly (a class or an alias), if any.
fn named(db: &ObjectDatabase, words: &str) -> Option<String> {
    if db.classes.contains_key(words) && words != GENERIC {
        return Some(words.to_string());
    }
    db.classes
        .iter()
        .find(|(_, c)| c.aliases.iter().any(|a| a == words))
        .map(|(n, _)| n.clone())
}

/// The class of a recorded object name (see the module doc); None: no class names it.
pub fn class_of(db: &ObjectDatabase, name: &str) -> Option<String> {
    if let Some(c) = named(db, name) {
        return Some(c);
    }
    let words: Vec<&str> = name.split('_').filter(|w| !w.is_empty()).collect();
    let mut best: Option<(usize, usize, String)> = None;
    for i in 0..words.len() {
        for j in i + 1..=words.len() {
            let Some(c) = named(db, &words[i..j].join("_")) else {
                continue;
            };
            let key = (j, j - i);
            if best.as_ref().is_none_or(|(e, l, _)| key > (*e, *l)) {
                best = Some((key.0, key.1, c));
            }
        }
    }
    best.map(|(_, _, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn db() -> ObjectDatabase {
        let path = lfd_tools_root().join("scenarios/objects.toml");
        toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
    }

    fn lfd_tools_root() -> std::path::PathBuf {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
    }

    #[test]
    fn the_head_noun_names_the_class() {
        let db = db();
        let c = |n: &str| class_of(&db, n);
        assert_eq!(c("mixing_bowl_green").as_deref(), Some("mixing_bowl"));
        assert_eq!(c("apple_juice_lid").as_deref(), Some("bottle_lid"));
        assert_eq!(c("apple_juice").as_deref(), Some("bottle"));
        assert_eq!(c("knife_black").as_deref(), Some("knife"));
        assert_eq!(c("cucumber_attachment").as_deref(), Some("cucumber"));
        assert_eq!(
            c("cutting_board_small").as_deref(),
            Some("cutting_board_small")
        );
        assert_eq!(c("draining_rack"), None);
        assert_eq!(c("generic"), None);
    }
}
