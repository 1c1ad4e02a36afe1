//! Scene files: TOML, described in `scenes/README.md`. Every field is
//! checked where it is read, so an error names the file, the line and the
//! field ("light[1].kind: expected one of point, rect, got `spot`");
//! unknown fields are errors.

mod build;
mod spec;
mod values;

use super::Scene;
use build::build;
use spec::SceneSpec;
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, PartialEq)]
pub struct SceneFile {
    pub scene: Scene,
    /// The file's `[render]` section: settings that flags override.
    pub render: crate::settings::RenderOverrides,
}

/// What is wrong with a scene file, and where.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct SceneError {
    pub file: PathBuf,
    /// 1-based line and column, when known.
    pub location: Option<(usize, usize)>,
    /// The field, e.g. `light[1].kind`; empty for the whole file.
    pub field: String,
    pub message: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((line, column)) = self.location {
            write!(f, ":{line}:{column}")?;
        }
        if !self.field.is_empty() {
            let parts: Vec<String> = self.field.split('.').map(clip).collect();
            write!(f, ": {}", parts.join("."))?;
        }
        write!(f, ": {}", clip_quoted(&self.message))
    }
}

/// The most characters of a name from the file a message echoes
/// (docs/limits.md): a 50 MB key must not make a 50 MB line.
const ECHOED_CHARS: usize = 24;

fn clip(s: &str) -> String {
    if s.chars().count() <= ECHOED_CHARS {
        s.to_string()
    } else {
        format!("{}…", s.chars().take(ECHOED_CHARS).collect::<String>())
    }
}

/// `message` with every `quoted` name (ours and serde's quote names so)
/// clipped to ECHOED_CHARS, and any text after an unclosed quote too.
fn clip_quoted(message: &str) -> String {
    let mut out = String::new();
    for (i, part) in message.split('`').enumerate() {
        if i > 0 {
            out.push('`');
        }
        // Odd parts are inside the quotes.
        out.push_str(&if i % 2 == 1 {
            clip(part)
        } else {
            part.to_string()
        });
    }
    out
}

/// Reads and checks a scene file.
pub fn load(path: &Path) -> Result<SceneFile, SceneError> {
    // A FIFO or a device would block the read, or never end it.
    crate::files::check_input(path).map_err(|message| SceneError {
        file: path.to_path_buf(),
        location: None,
        field: String::new(),
        message: format!("the scene file {message}"),
    })?;
    let text = std::fs::read_to_string(path).map_err(|e| SceneError {
        file: path.to_path_buf(),
        location: None,
        field: String::new(),
        message: format!("cannot read the scene file ({e}); check the path"),
    })?;
    parse(&text, path)
}

/// Parses scene-file text; `file` names it in errors, and its folder is
/// where the paths it holds (meshes) start.
pub fn parse(text: &str, file: &Path) -> Result<SceneFile, SceneError> {
    let located = |span: Option<Range<usize>>, field: String, message: String| SceneError {
        file: file.to_path_buf(),
        location: span.map(|s| line_column(text, s.start)),
        field,
        message,
    };
    let spec: SceneSpec =
        serde_path_to_error::deserialize(toml::Deserializer::new(text)).map_err(|e| {
            let field = field_path(e.path());
            let inner = e.into_inner();
            // One line: toml's syntax messages span several.
            let message = inner
                .message()
                .trim()
                .lines()
                .collect::<Vec<_>>()
                .join("; ");
            located(inner.span(), field, message)
        })?;
    let base = file.parent().unwrap_or(Path::new(""));
    build(spec, base).map_err(|e| located(Some(e.span), e.field, e.message))
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// `light[1].kind`, leaving out the segments `toml::Spanned` adds.
fn field_path(path: &serde_path_to_error::Path) -> String {
    let mut out = String::new();
    for segment in path.iter() {
        match segment {
            serde_path_to_error::Segment::Seq { index } => out.push_str(&format!("[{index}]")),
            serde_path_to_error::Segment::Map { key }
            | serde_path_to_error::Segment::Enum { variant: key } => {
                if key.starts_with("$__") {
                    continue;
                }
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(key);
            }
            serde_path_to_error::Segment::Unknown => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Camera;
    use glam::Vec3;

    fn error(text: &str) -> SceneError {
        parse(text, Path::new("test.toml")).expect_err("an error")
    }

    const MINIMAL: &str = r#"
[camera]
kind = "pinhole"
origin = [0, -2, 2]
target = [0, 0, 0]

[[light]]
kind = "point"
position = [0, 0, 2]
intensity = 1.0
"#;

    /// An array of the wrong length is refused, naming the field and both
    /// lengths, not cut to the length the field takes.
    #[test]
    fn arrays_of_the_wrong_length_are_refused() {
        for (from, to, field) in [
            (
                "origin = [0, -2, 2]",
                "origin = [0, -2, 2, 7]",
                "camera.origin",
            ),
            ("origin = [0, -2, 2]", "origin = [0, -2]", "camera.origin"),
            (
                "position = [0, 0, 2]",
                "position = [0, 0, 2, 1]",
                "light[0].position",
            ),
        ] {
            let e = error(&MINIMAL.replace(from, to));
            assert_eq!(e.field, field, "{e}");
            assert!(e.message.contains("exactly 3"), "{e}");
        }
        let shapes = [
            ("kind = \"convex\"\nplanes = [[1, 0, 0, 1, 9], [-1, 0, 0, 1], [0, 1, 0, 1], [0, -1, 0, 1], [0, 0, 1, 1], [0, 0, -1, 1]]", "exactly 4"),
            ("kind = \"prism\"\nvertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]\naxis = [0, 0, 1]", "exactly 3"),
        ];
        for (shape, length) in shapes {
            let text = format!(
                "{MINIMAL}\n[materials.glass]\nkind = \"dielectric\"\nior = 1.5\n\n[[surface]]\n{shape}\nmaterial = \"glass\"\n"
            );
            let e = error(&text);
            assert!(e.field.starts_with("surface[0]"), "{e}");
            assert!(e.message.contains(length), "{e}");
        }
        let wave = format!(
            "{MINIMAL}\n[water]\nrest_height = 0.5\nior = 1.33\nwaves = [{{ amplitude = 0.01, k = [1, 2, 3], phase = 0 }}]\n"
        );
        let e = error(&wave);
        assert!(e.message.contains("exactly 2"), "{e}");
    }

    #[test]
    fn minimal_file_parses_with_defaults() {
        let file = parse(MINIMAL, Path::new("m.toml")).unwrap();
        assert_eq!(file.scene.ambient_irradiance, 0.0);
        assert!(file.scene.water.is_none());
        assert!(matches!(
            file.scene.camera,
            Camera::Pinhole {
                fov_y_degrees: 45.0,
                up: Vec3::Z,
                ..
            }
        ));
    }

    #[test]
    fn errors_name_line_and_field() {
        let e = error(&MINIMAL.replace("kind = \"point\"", "kind = \"spot\""));
        assert_eq!(e.field, "light[0].kind");
        assert_eq!(e.location.map(|l| l.0), Some(8));
        assert!(e.message.contains("expected one of point, rect"), "{e}");
        assert!(e.to_string().starts_with("test.toml:8:"), "{e}");
    }

    #[test]
    fn unknown_field_is_an_error() {
        let e = error(&format!("{MINIMAL}colour = [1, 1, 1]\n"));
        assert_eq!(e.field, "light[0].colour");
        assert!(e.message.contains("unknown field"), "{e}");
    }

    #[test]
    fn wrong_kind_of_field_is_an_error() {
        let e = error(&format!("{MINIMAL}radiance = 3.0\n"));
        assert_eq!(e.field, "light[0]");
        assert!(e.message.contains("not a field of a point light"), "{e}");
    }
}
