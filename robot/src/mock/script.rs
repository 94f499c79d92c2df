//! The mock robot as a YAML file (`reel run --backend mock --mock FILE`, the `mock:` backend of
//! a `reel test` case): per arm, its state, pose and registration and what each move and jaw
//! command does; the camera's calibration and pairs. The format is in docs/testing.md.
//!
//! ```yaml
//! arms:
//!   psm1:
//!     start: [0, 0, 100mm]          # tool tip, base frame
//!     moves: [succeed, {succeed: 250ms}, {fail: "joint limit"}, busy, {fault: 300ms}]
//!     then: succeed                 # once `moves` is used up
//!     jaw: [holds, empty, {slip: 500ms}]
//! camera:
//!   frames: [{left: left.png, right: right.png}]    # or `scene: …yaml` (+ `seed:`)
//! ```
//!
//! Errors name the file, line and column, the field and the value, with the line and a caret
//! (the tree loader's diagnostics), and "did you mean" for misspelt fields.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use reel_engine::diagnostic::{Diagnostic, Sources, render_all};
use reel_engine::registry::suggest;
use reel_engine::fields::Fields;
use reel_engine::value::{PortType, Value, parse_length_m};
use reel_engine::yaml::{self, Node};
use reel_geometry::frames::{Pose, Registration};

use super::{MockRobot, Outcome};
use crate::interface::{ArmId, ArmState, Image, OperatingState, StereoCalibration, StereoFrame};

/// A mock script that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum MockScriptError {
    #[error("cannot read mock script `{path}`: {source}")]
    Read { path: PathBuf, source: std::io::Error },
    /// Problems in the file, rendered with positions (`--> file:line:col`, the line, a caret).
    #[error("{rendered}")]
    Invalid { path: PathBuf, problems: usize, rendered: String },
}

/// What one arm does.
#[derive(Debug, Clone, Default)]
pub struct ArmScript {
    pub state: Option<OperatingState>,
    pub start: Option<Pose>,
    pub registration: Option<Registration>,
    pub moves: Vec<Outcome>,
    pub then_move: Option<Outcome>,
    pub jaw: Vec<Outcome>,
    pub then_jaw: Option<Outcome>,
}

/// Where the camera's pairs come from.
#[derive(Debug, Clone, Default)]
pub struct CameraScript {
    pub calibration: Option<StereoCalibration>,
    /// Pairs read from image files, in capture order.
    pub frames: Vec<StereoFrame>,
    /// A simulated scene to render the pair from (and take the calibration, registrations and
    /// arm poses of), with its seed: built by whoever runs the script (it needs the simulator).
    pub scene: Option<(PathBuf, u64)>,
}

/// A parsed mock script.
#[derive(Debug, Clone, Default)]
pub struct MockScript {
    pub path: PathBuf,
    pub arms: [ArmScript; 2],
    pub camera: CameraScript,
}

const TOP: [&str; 2] = ["arms", "camera"];
const ARM_FIELDS: [&str; 8] = ["state", "homed", "start", "registration", "moves", "then", "jaw", "jaw_then"];
const CAMERA_FIELDS: [&str; 4] = ["calibration", "frames", "scene", "seed"];
const CALIBRATION_FIELDS: [&str; 7] = ["width_px", "height_px", "fx_px", "fy_px", "cx_px", "cy_px", "baseline"];
const MOVE_OUTCOMES: [&str; 5] = ["succeed", "busy", "fault", "fail", "unreachable"];
const JAW_OUTCOMES: [&str; 9] = ["succeed", "busy", "fault", "fail", "unreachable", "holds", "empty", "pinch", "slip"];

/// How long a scripted command takes unless the script says.
const DEFAULT_AFTER_MS: u64 = 10;

impl MockScript {
    /// Reads and checks a script file (image files it names are read too).
    pub fn load(path: &Path) -> Result<MockScript, MockScriptError> {
        let text = reel_engine::read::read_text_io(path).map_err(|source| MockScriptError::Read { path: path.to_path_buf(), source })?;
        Self::parse(path, &text)
    }

    /// Checks a script given as text; relative file names resolve against `path`'s folder.
    pub fn parse(path: &Path, text: &str) -> Result<MockScript, MockScriptError> {
        let mut sources = Sources::default();
        let id = sources.add(path.to_path_buf(), text.to_string());
        let mut p = Parser(Fields::new(id, path));
        let mut script = MockScript { path: path.to_path_buf(), ..Default::default() };
        match yaml::parse(text) {
            Ok(doc) if doc.is_null() => {}
            Ok(doc) => p.script(&doc, &mut script),
            Err(e) => p.error(e.span, format!("invalid YAML: {}", e.message)),
        }
        if p.diags.is_empty() {
            Ok(script)
        } else {
            Err(MockScriptError::Invalid { path: path.to_path_buf(), problems: p.diags.len(), rendered: render_all(&p.diags, &sources).trim_end().to_string() })
        }
    }

    /// Sets `mock` up as the script says: arm states, poses, registrations and outcomes, the
    /// camera's calibration and pairs from files. (A `camera.scene` is left to the caller.)
    pub fn apply(&self, mock: &MockRobot) {
        for id in ArmId::ALL {
            let s = &self.arms[id as usize];
            let arm = mock.mock_arm(id);
            if let Some(st) = s.state {
                arm.set_state(st);
            }
            if let Some(p) = s.start {
                arm.set_pose(p);
            }
            if let Some(r) = s.registration {
                mock.set_registration(id, r);
            }
            arm.script_moves(s.moves.iter().cloned());
            arm.script_jaw(s.jaw.iter().cloned());
            arm.set_defaults(s.then_move.clone().unwrap_or(super::DEFAULT_OUTCOME), s.then_jaw.clone().unwrap_or(super::DEFAULT_OUTCOME));
        }
        if let Some(c) = self.camera.calibration {
            mock.mock_camera().set_calibration(c);
        }
        if !self.camera.frames.is_empty() {
            mock.mock_camera().set_frames(self.camera.frames.clone());
        }
    }
}

/// The script's fields (`Fields` gives `error`, `known`, `file`, `duration`).
struct Parser(Fields);

impl std::ops::Deref for Parser {
    type Target = Fields;
    fn deref(&self) -> &Fields {
        &self.0
    }
}

impl std::ops::DerefMut for Parser {
    fn deref_mut(&mut self) -> &mut Fields {
        &mut self.0
    }
}

impl Parser {
    fn script(&mut self, doc: &Node, out: &mut MockScript) {
        if !self.known(doc, "a mock script", &TOP) {
            return;
        }
        if let Some(arms) = doc.get("arms") {
            if let Some(entries) = arms.as_map() {
                for (k, v) in entries {
                    match k.name.to_ascii_lowercase().as_str() {
                        "psm1" => self.arm(v, &k.name, &mut out.arms[0]),
                        "psm2" => self.arm(v, &k.name, &mut out.arms[1]),
                        other => {
                            let d = Diagnostic::error(self.id, k.span, format!("unknown arm `{other}` (psm1 or psm2)")).with_suggestion(suggest(other, ["psm1", "psm2"].into_iter()));
                            self.diags.push(d);
                        }
                    }
                }
            } else {
                self.error(arms.span, format!("`arms` maps psm1 / psm2 to what they do, found {}", arms.shape()));
            }
        }
        if let Some(c) = doc.get("camera") {
            self.camera(c, &mut out.camera);
        }
    }

    fn arm(&mut self, node: &Node, name: &str, out: &mut ArmScript) {
        if !self.known(node, &format!("arm `{name}`"), &ARM_FIELDS) {
            return;
        }
        let mut state = OperatingState { state: ArmState::Enabled, is_homed: true, is_busy: false };
        let mut set = false;
        if let Some(s) = node.get("state") {
            set = true;
            state.state = match s.as_str().map(str::to_ascii_lowercase).as_deref() {
                Some("enabled") => ArmState::Enabled,
                Some("disabled") => ArmState::Disabled,
                Some("paused") => ArmState::Paused,
                Some("fault") => ArmState::Fault,
                _ => {
                    self.error(s.span, format!("`{name}.state`: expected enabled, disabled, paused or fault, found `{}`", s.as_str().unwrap_or(s.shape())));
                    ArmState::Enabled
                }
            };
        }
        if let Some(h) = node.get("homed") {
            set = true;
            match h.as_str() {
                Some("true") => state.is_homed = true,
                Some("false") => state.is_homed = false,
                _ => self.error(h.span, format!("`{name}.homed`: expected true or false, found `{}`", h.as_str().unwrap_or(h.shape()))),
            }
        }
        if set {
            out.state = Some(state);
        }
        out.start = node.get("start").and_then(|p| self.pose(p, &format!("{name}.start")));
        out.registration = node.get("registration").and_then(|p| self.pose(p, &format!("{name}.registration"))).map(Registration::new);
        if let Some(m) = node.get("moves") {
            out.moves = self.outcomes(m, &format!("{name}.moves"), &MOVE_OUTCOMES);
        }
        if let Some(t) = node.get("then") {
            out.then_move = self.outcome(t, &format!("{name}.then"), &MOVE_OUTCOMES);
        }
        if let Some(j) = node.get("jaw") {
            out.jaw = self.outcomes(j, &format!("{name}.jaw"), &JAW_OUTCOMES);
        }
        if let Some(t) = node.get("jaw_then") {
            out.then_jaw = self.outcome(t, &format!("{name}.jaw_then"), &JAW_OUTCOMES);
        }
    }

    fn pose(&mut self, node: &Node, field: &str) -> Option<Pose> {
        match PortType::Pose.parse_literal(node) {
            Ok(Value::Pose(p)) => {
                let [x, y, z] = p.xyz_m;
                let [qx, qy, qz, qw] = p.quat_xyzw;
                Some(Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_quaternion(Quaternion::new(qw, qx, qy, qz))))
            }
            Ok(_) => None,
            Err(e) => {
                self.error(node.span, format!("`{field}`: {e}"));
                None
            }
        }
    }

    fn outcomes(&mut self, node: &Node, field: &str, allowed: &[&str]) -> Vec<Outcome> {
        match node.as_seq() {
            Some(items) => items.iter().enumerate().filter_map(|(i, n)| self.outcome(n, &format!("{field}[{i}]"), allowed)).collect(),
            None => self.outcome(node, field, allowed).into_iter().collect(),
        }
    }

    fn duration_ms(&mut self, node: &Node, field: &str) -> Option<u64> {
        self.duration(node, field).map(|d| d.as_millis() as u64)
    }

    /// `succeed`, `{succeed: 250ms}`, `{fail: reason}`, `{fail: {reason: …, after: 50ms}}`, …
    fn outcome(&mut self, node: &Node, field: &str, allowed: &[&str]) -> Option<Outcome> {
        let (kind, kspan, arg) = match (&node.kind, node.as_map()) {
            (yaml::NodeKind::Scalar(s, _), _) => (s.clone(), node.span, None),
            (_, Some([(k, v)])) => (k.name.clone(), k.span, Some(v)),
            _ => {
                self.error(node.span, format!("`{field}`: an outcome is a word ({}) or a one-key mapping like `{{succeed: 250ms}}`", allowed.join(", ")));
                return None;
            }
        };
        if !allowed.contains(&kind.as_str()) {
            let jaw_only = JAW_OUTCOMES.contains(&kind.as_str());
            let d = Diagnostic::error(self.id, kspan, format!("`{field}`: unknown outcome `{kind}`{}", if jaw_only { " for a move (it is a jaw outcome)" } else { "" })).with_help(match suggest(&kind, allowed.iter().copied()) {
                Some(s) => format!("did you mean `{s}`?"),
                None => format!("outcomes here: {}", allowed.join(", ")),
            });
            self.diags.push(d);
            return None;
        }
        // The argument: a duration (after), or a reason, or {reason, after} / {after, slip_after}.
        let mut after = DEFAULT_AFTER_MS;
        let mut reason = None;
        let mut slip_after = 500;
        match arg {
            None => {}
            Some(a) if a.as_map().is_some() => {
                let known: &[&str] = if kind == "slip" { &["after", "slip_after"] } else { &["reason", "after"] };
                self.known(a, &format!("`{field}` ({kind})"), known);
                if let Some(t) = a.get("after") {
                    after = self.duration_ms(t, &format!("{field}.after"))?;
                }
                if let Some(t) = a.get("slip_after") {
                    slip_after = self.duration_ms(t, &format!("{field}.slip_after"))?;
                }
                reason = a.get("reason").and_then(|r| r.as_str()).map(str::to_string);
            }
            Some(a) if matches!(kind.as_str(), "fail" | "unreachable") => reason = a.as_str().map(str::to_string),
            Some(a) if kind == "slip" => slip_after = self.duration_ms(a, field)?,
            Some(a) => after = self.duration_ms(a, field)?,
        }
        Some(match kind.as_str() {
            "succeed" => Outcome::Succeed { after_ms: after },
            "busy" => Outcome::NeverFinish,
            "fault" => Outcome::Fault { after_ms: after },
            "fail" | "unreachable" => Outcome::Fail { after_ms: after, unreachable: kind == "unreachable", reason: reason.unwrap_or_else(|| format!("scripted {kind}")) },
            "holds" => Outcome::Hold { after_ms: after },
            "empty" => Outcome::Empty { after_ms: after },
            "pinch" => Outcome::Pinch { after_ms: after },
            _ => Outcome::Slip { after_ms: after, slip_after_ms: slip_after },
        })
    }

    fn camera(&mut self, node: &Node, out: &mut CameraScript) {
        if !self.known(node, "`camera`", &CAMERA_FIELDS) {
            return;
        }
        if let Some(c) = node.get("calibration") {
            out.calibration = self.calibration(c);
        }
        if let (Some(f), Some(s)) = (node.get("frames"), node.get("scene")) {
            let _ = f;
            self.error(s.span, "`camera` takes `frames:` (image files) or `scene:` (a rendered scene), not both");
        }
        if let Some(s) = node.get("scene") {
            let seed = match node.get("seed") {
                None => 0,
                Some(n) => match n.as_str().and_then(|t| t.parse::<u64>().ok()) {
                    Some(v) => v,
                    None => {
                        self.error(n.span, format!("`camera.seed`: expected a whole number, found `{}`", n.as_str().unwrap_or(n.shape())));
                        0
                    }
                },
            };
            if let Some(p) = self.file(s, "camera.scene") {
                out.scene = Some((p, seed));
            }
        }
        if let Some(f) = node.get("frames") {
            let Some(items) = f.as_seq() else {
                self.error(f.span, format!("`camera.frames` is a list of `{{left: FILE, right: FILE}}`, found {}", f.shape()));
                return;
            };
            for (i, item) in items.iter().enumerate() {
                let what = format!("`camera.frames[{i}]`");
                if !self.known(item, &what, &["left", "right"]) {
                    continue;
                }
                let (Some(l), Some(r)) = (item.get("left"), item.get("right")) else {
                    self.error(item.span, format!("{what} needs `left:` and `right:` image files"));
                    continue;
                };
                let (Some(left), Some(right)) = (self.image(l, &format!("camera.frames[{i}].left")), self.image(r, &format!("camera.frames[{i}].right"))) else { continue };
                if (left.width, left.height) != (right.width, right.height) {
                    self.error(r.span, format!("{what}: the right image is {}x{}, the left {}x{}", right.width, right.height, left.width, left.height));
                    continue;
                }
                out.frames.push(StereoFrame { left, right, stamp_s: 0.0 });
            }
            if let Some(first) = out.frames.first() {
                let (w, h) = (first.left.width, first.left.height);
                let c = out.calibration.get_or_insert(StereoCalibration { width_px: w, height_px: h, cx_px: w as f64 / 2.0, cy_px: h as f64 / 2.0, ..super::camera::DEFAULT_CALIBRATION });
                if (c.width_px, c.height_px) != (w, h) {
                    self.error(f.span, format!("`camera.frames`: the images are {w}x{h}, the calibration says {}x{}", c.width_px, c.height_px));
                }
            }
        }
    }

    fn calibration(&mut self, node: &Node) -> Option<StereoCalibration> {
        if !self.known(node, "`camera.calibration`", &CALIBRATION_FIELDS) {
            return None;
        }
        let mut c = super::camera::DEFAULT_CALIBRATION;
        let num = |p: &mut Parser, key: &str| -> Option<f64> {
            let n = node.get(key)?;
            let v = if key == "baseline" { n.as_str().map(parse_length_m) } else { n.as_str().map(|t| t.parse::<f64>().map_err(|_| format!("expected a number, found `{t}`"))) };
            match v {
                Some(Ok(x)) if x.is_finite() && x > 0.0 => Some(x),
                Some(Ok(x)) => {
                    p.error(n.span, format!("`camera.calibration.{key}`: must be positive, found {x}"));
                    None
                }
                Some(Err(e)) => {
                    p.error(n.span, format!("`camera.calibration.{key}`: {e}"));
                    None
                }
                None => {
                    p.error(n.span, format!("`camera.calibration.{key}`: expected a number, found {}", n.shape()));
                    None
                }
            }
        };
        if let Some(v) = num(self, "width_px") {
            c.width_px = v as u32;
            c.cx_px = v / 2.0;
        }
        if let Some(v) = num(self, "height_px") {
            c.height_px = v as u32;
            c.cy_px = v / 2.0;
        }
        c.fx_px = num(self, "fx_px").unwrap_or(c.fx_px);
        c.fy_px = num(self, "fy_px").unwrap_or(c.fx_px);
        c.cx_px = num(self, "cx_px").unwrap_or(c.cx_px);
        c.cy_px = num(self, "cy_px").unwrap_or(c.cy_px);
        c.baseline_m = num(self, "baseline").unwrap_or(c.baseline_m);
        Some(c)
    }

    fn image(&mut self, node: &Node, field: &str) -> Option<Image> {
        let path = self.file(node, field)?;
        match read_png(&path) {
            Ok(img) => Some(img),
            Err(e) => {
                self.error(node.span, format!("`{field}`: cannot read `{}` as a PNG: {e}", path.display()));
                None
            }
        }
    }
}

/// An 8-bit PNG (grey, grey + alpha, RGB or RGBA) as RGB.
fn read_png(path: &Path) -> Result<Image, String> {
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder.read_info().map_err(|e| e.to_string())?;
    // The size from the header, before the (possibly enormous) buffer is allocated.
    let (w, h) = (reader.info().width, reader.info().height);
    let max = reel_engine::limits::MAX_IMAGE_PIXELS;
    if u64::from(w) * u64::from(h) > max {
        return Err(format!("it is {w} × {h} pixels, more than the limit of {max} (see docs/limits.md)"));
    }
    let mut buf = vec![0; reader.output_buffer_size().ok_or("image too large")?];
    let info = reader.next_frame(&mut buf).map_err(|e| e.to_string())?;
    let px = (info.width * info.height) as usize;
    let rgb: Vec<u8> = match info.color_type {
        png::ColorType::Rgb => buf[..px * 3].to_vec(),
        png::ColorType::Rgba => buf[..px * 4].chunks(4).flat_map(|c| [c[0], c[1], c[2]]).collect(),
        png::ColorType::Grayscale => buf[..px].iter().flat_map(|&g| [g, g, g]).collect(),
        png::ColorType::GrayscaleAlpha => buf[..px * 2].chunks(2).flat_map(|c| [c[0], c[0], c[0]]).collect(),
        png::ColorType::Indexed => return Err("indexed colour after expansion".into()),
    };
    Ok(Image { width: info.width, height: info.height, rgb })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A PNG of `w` × `h` pixels that is only its header (and an empty image chunk): what
    /// an image bomb looks like before it is decoded.
    fn png_header_only(w: u32, h: u32) -> Vec<u8> {
        fn crc32(data: &[u8]) -> u32 {
            let mut c = 0xffff_ffffu32;
            for &b in data {
                c ^= u32::from(b);
                for _ in 0..8 {
                    c = if c & 1 != 0 { 0xedb8_8320 ^ (c >> 1) } else { c >> 1 };
                }
            }
            !c
        }
        let chunk = |kind: &[u8], data: &[u8]| {
            let mut v = (data.len() as u32).to_be_bytes().to_vec();
            let body: Vec<u8> = kind.iter().chain(data).copied().collect();
            v.extend(&body);
            v.extend(crc32(&body).to_be_bytes());
            v
        };
        let mut ihdr = w.to_be_bytes().to_vec();
        ihdr.extend(h.to_be_bytes());
        ihdr.extend([8, 2, 0, 0, 0]); // 8-bit RGB
        let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
        png.extend(chunk(b"IHDR", &ihdr));
        png.extend(chunk(b"IDAT", &[]));
        png.extend(chunk(b"IEND", &[]));
        png
    }

    proptest::proptest! {
        /// Mock scripts of arbitrary shape: a script or positioned errors, never a panic.
        #[test]
        fn arbitrary_scripts_never_panic(
            lines in proptest::collection::vec(
                (0usize..4, proptest::sample::select(vec!["arms:", "psm1:", "psm2:", "start:", "moves:", "then:", "jaw:", "state:", "registration:", "camera:", "frames:", "- ", "{", "[", "&a", "*a", "---"]),
                 proptest::sample::select(vec!["", " succeed", " [succeed, busy]", " {fault: 1e30s}", " {slip: -1s}", " [0, 0, 100mm]", " [1e308m, 0, 0]", " holds", " ~", " {left: /dev/zero, right: x.png}"])),
                0..12
            )
        ) {
            let text: String = lines.iter().map(|(ind, k, v)| format!("{}{}{}\n", "  ".repeat(*ind), k, v)).collect();
            let _ = MockScript::parse(Path::new("mock.yaml"), &text);
        }

        /// Arbitrary bytes, and a real header followed by arbitrary bytes, as a PNG.
        #[test]
        fn arbitrary_pngs_never_panic(tail in proptest::collection::vec(proptest::num::u8::ANY, 0..200), w in 0u32..2048, h in 0u32..2048) {
            let dir = tempfile::tempdir().unwrap();
            let p = dir.path().join("x.png");
            std::fs::write(&p, &tail).unwrap();
            let _ = read_png(&p);
            let mut bytes = png_header_only(w, h);
            bytes.truncate(33);
            bytes.extend(&tail);
            std::fs::write(&p, &bytes).unwrap();
            let _ = read_png(&p);
        }
    }

    #[test]
    fn an_image_too_large_is_refused_from_its_header() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bomb.png");
        std::fs::write(&p, png_header_only(30_000, 30_000)).unwrap();
        let e = read_png(&p).map(|_| ()).unwrap_err();
        assert!(e.contains("30000 × 30000 pixels, more than the limit"), "{e}");
    }

    fn parse(text: &str) -> Result<MockScript, String> {
        MockScript::parse(Path::new("mock.yaml"), text).map_err(|e| e.to_string())
    }

    #[test]
    fn outcomes_table() {
        let s = parse("arms:\n  psm1:\n    moves: [succeed, {succeed: 250ms}, {fail: joint limit}, {unreachable: {reason: too far, after: 5ms}}, busy, {fault: 300ms}]\n    jaw: [holds, {empty: 20ms}, {slip: 500ms}, {slip: {after: 30ms, slip_after: 1s}}]\n    then: {fault: 1s}\n").unwrap();
        let a = &s.arms[0];
        assert_eq!(
            a.moves,
            vec![
                Outcome::Succeed { after_ms: 10 },
                Outcome::Succeed { after_ms: 250 },
                Outcome::Fail { after_ms: 10, unreachable: false, reason: "joint limit".into() },
                Outcome::Fail { after_ms: 5, unreachable: true, reason: "too far".into() },
                Outcome::NeverFinish,
                Outcome::Fault { after_ms: 300 },
            ]
        );
        assert_eq!(a.jaw, vec![Outcome::Hold { after_ms: 10 }, Outcome::Empty { after_ms: 20 }, Outcome::Slip { after_ms: 10, slip_after_ms: 500 }, Outcome::Slip { after_ms: 30, slip_after_ms: 1000 }]);
        assert_eq!(a.then_move, Some(Outcome::Fault { after_ms: 1000 }));
    }

    #[test]
    fn errors_name_the_position_the_field_and_the_value() {
        let cases = [
            ("arms:\n  psm3: {}\n", "mock.yaml:2:3", "unknown arm `psm3` (psm1 or psm2)"),
            ("arms:\n  psm1:\n    moves: [succeed, {succed: 2s}]\n", "mock.yaml:3:23", "`psm1.moves[1]`: unknown outcome `succed`"),
            ("arms:\n  psm1:\n    moves: [holds]\n", "mock.yaml:3:13", "unknown outcome `holds` for a move (it is a jaw outcome)"),
            ("arms:\n  psm1:\n    moves: [{succeed: fast}]\n", "mock.yaml:3:23", "`psm1.moves[0]`: expected duration like `0.5s` or `500ms`, found `fast`"),
            ("arms:\n  psm1:\n    start: [0, 0, 15]\n", "mock.yaml:3:12", "`psm1.start`: length `15` needs a unit"),
            ("arms:\n  psm1:\n    stat: fault\n", "mock.yaml:3:5", "unknown field `stat` of arm `psm1`"),
            ("camera:\n  frames: [{left: nope.png, right: nope.png}]\n", "mock.yaml:2:19", "`camera.frames[0].left`: no file `nope.png`"),
            ("arms: [1, 2\n", "mock.yaml:", "invalid YAML"),
        ];
        for (src, at, want) in cases {
            let e = parse(src).unwrap_err();
            assert!(e.contains(at) && e.contains(want), "{src:?}: want {at} {want:?}, got\n{e}");
        }
        assert!(parse("arms:\n  psm1:\n    stat: fault\n").unwrap_err().contains("did you mean `state`?"));
    }
}
