//! Scene files of arbitrary damage (docs/limits.md, "Property tests"): a shipped scene cut
//! short, with a character replaced, a line dropped or doubled, a number made huge, negative or
//! not a number, or a key renamed, is either a scene the world can be built from or an error
//! naming the file — never a panic. Run longer with `PROPTEST_CASES=5000 cargo test -p
//! reel-sim --test scene_properties`.

use proptest::prelude::*;
use reel_sim::scene::SceneConfig;
use reel_sim::world::World;

fn shipped() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/medium-7.yaml")).expect("scenes/medium-7.yaml")
}

/// One damage applied to the text at a position given as a fraction of its length.
#[derive(Debug, Clone)]
enum Damage {
    Truncate(f64),
    Replace(f64, char),
    DropLine(f64),
    DoubleLine(f64),
    Number(f64, &'static str),
    RenameKey(f64),
}

fn damage() -> impl Strategy<Value = Damage> {
    let at = 0.0..1.0f64;
    prop_oneof![
        at.clone().prop_map(Damage::Truncate),
        (at.clone(), prop::sample::select(vec![':', '-', '[', ']', '{', '}', '#', '&', '*', '\t', '\u{feff}', '0', 'x', ' '])).prop_map(|(a, c)| Damage::Replace(a, c)),
        at.clone().prop_map(Damage::DropLine),
        at.clone().prop_map(Damage::DoubleLine),
        (at.clone(), prop::sample::select(vec!["1e300", "-1e300", "NaN", ".inf", "-0.5", "0", "1e-300", "99999999999", "\"x\""])).prop_map(|(a, n)| Damage::Number(a, n)),
        at.prop_map(Damage::RenameKey),
    ]
}

fn apply(text: &str, d: &Damage) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let line = |a: f64| ((a * lines.len() as f64) as usize).min(lines.len().saturating_sub(1));
    let char_at = |a: f64| {
        let n = text.chars().count();
        ((a * n as f64) as usize).min(n.saturating_sub(1))
    };
    match d {
        Damage::Truncate(a) => text.chars().take(char_at(*a)).collect(),
        Damage::Replace(a, c) => text.chars().enumerate().map(|(i, x)| if i == char_at(*a) { *c } else { x }).collect(),
        Damage::DropLine(a) => lines.iter().enumerate().filter(|(i, _)| *i != line(*a)).map(|(_, l)| format!("{l}\n")).collect(),
        Damage::DoubleLine(a) => lines.iter().enumerate().flat_map(|(i, l)| if i == line(*a) { vec![l.to_string(), l.to_string()] } else { vec![l.to_string()] }).map(|l| l + "\n").collect(),
        Damage::Number(a, n) => {
            // the first number on or after the line
            let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            for l in out.iter_mut().skip(line(*a)) {
                if let Some(start) = l.find(|c: char| c.is_ascii_digit()) {
                    let end = l[start..].find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-')).map(|e| start + e).unwrap_or(l.len());
                    l.replace_range(start..end, n);
                    break;
                }
            }
            out.iter().map(|l| format!("{l}\n")).collect()
        }
        Damage::RenameKey(a) => lines.iter().enumerate().map(|(i, l)| if i == line(*a) { format!("{}\n", l.replacen(':', "_typo:", 1)) } else { format!("{l}\n") }).collect(),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]
    #[test]
    fn damaged_scenes_are_scenes_or_errors_naming_the_file(d in prop::collection::vec(damage(), 1..3)) {
        let mut text = shipped();
        for x in &d {
            text = apply(&text, x);
        }
        match SceneConfig::from_yaml(&text, "damaged.yaml") {
            Ok(scene) => {
                // a scene that loads can be built and stepped
                let mut w = World::new(scene, 1);
                for _ in 0..3 {
                    w.step();
                }
            }
            Err(e) => prop_assert!(e.to_string().contains("damaged.yaml"), "{e}"),
        }
    }
}
