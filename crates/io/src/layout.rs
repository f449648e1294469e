//! Layout files (TOML, see `docs/layout.md`); a built-in name (`builtin`, `eyantra2012`) is
//! accepted wherever a path is.

use std::path::Path;

use tagtrail_markers::{Layout, builtin};

use crate::IoError;
use crate::error::{read_text, write_bytes};

/// Loads a layout from a built-in name or a TOML file.
pub fn load_layout(name_or_path: &str) -> Result<Layout, IoError> {
    if let Some(l) = builtin::by_name(name_or_path) {
        return Ok(l);
    }
    let path = Path::new(name_or_path);
    if !path.exists() {
        return Err(IoError::format(
            path,
            format!(
                "no such layout file, and not a built-in layout ({})",
                builtin::NAMES.join(", ")
            ),
        ));
    }
    let text = read_text(path)?;
    Layout::from_toml_str(&text).map_err(|e| IoError::format(path, e.to_string()))
}

/// Writes a layout as TOML.
pub fn save_layout(path: &Path, layout: &Layout) -> Result<(), IoError> {
    write_bytes(path, layout.to_toml_string().as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_names_and_files_load() {
        assert_eq!(load_layout("builtin").unwrap(), builtin::builtin_arena());
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.toml");
        save_layout(&p, &builtin::eyantra2012()).unwrap();
        assert_eq!(
            load_layout(p.to_str().unwrap()).unwrap(),
            builtin::eyantra2012()
        );
        std::fs::write(&p, "name = \"x\"\n").unwrap();
        let e = load_layout(p.to_str().unwrap()).unwrap_err().to_string();
        assert!(e.contains("a.toml") && e.contains("missing field"), "{e}");
        assert!(
            load_layout("nope-not-a-file")
                .unwrap_err()
                .to_string()
                .contains("built-in")
        );
    }
}
