//! The single joint's actuator file and the shared TOML reader: errors carry their line, column and
//! key as fields, and print them as `file: line L, column C (`key`): message`.

use std::path::Path;

use armsim_model::{ActuatorFile, ActuatorFileError};

const PAPER: &str = include_str!("../../../assets/actuators/paper.toml");

#[test]
fn the_bundled_file_loads_and_a_wrong_value_names_its_line_column_and_key() {
    let file = ActuatorFile::parse(PAPER, Path::new("paper.toml")).unwrap();
    assert!(file.pd.kp > 0.0);
    // Replace the value of `kp` by a string: a type error at that value.
    let (line_no, line) = PAPER
        .lines()
        .enumerate()
        .find(|(_, l)| l.trim_start().starts_with("kp"))
        .unwrap();
    let bad = PAPER.replacen(line, "kp = \"five\"", 1);
    let err = ActuatorFile::parse(&bad, Path::new("bad.toml")).unwrap_err();
    let ActuatorFileError::Parse { path, error } = &err else {
        panic!("expected a parse error, got {err}");
    };
    assert_eq!(path, Path::new("bad.toml"));
    assert_eq!(error.line, Some(line_no as u32 + 1));
    assert_eq!(error.column, Some(6));
    assert_eq!(error.key.as_deref(), Some("kp"));
    let text = err.to_string();
    assert!(
        text.starts_with(&format!(
            "bad.toml: line {}, column 6 (`kp`): ",
            line_no + 1
        )),
        "{text}"
    );
}

#[test]
fn a_folder_or_a_device_is_refused_before_it_is_read() {
    for path in [
        Path::new("/dev/zero"),
        Path::new(env!("CARGO_MANIFEST_DIR")),
    ] {
        let err = ActuatorFile::load(path).unwrap_err();
        assert!(
            matches!(err, ActuatorFileError::Read { .. }),
            "{}: {err}",
            path.display()
        );
        assert!(err.to_string().contains("not a regular file"), "{err}");
    }
}
