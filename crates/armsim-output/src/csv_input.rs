//! What every CSV reader (bench logs, recorded paths, recordings, locked tests) says about a header
//! it cannot use: a file written with another separator (a spreadsheet's semicolons where the
//! decimal mark is a comma, a tab-separated export) reads as one column whose name holds them all.

/// `" (…)"` naming the separator where `fields`, a parsed header, is one field holding a semicolon,
/// a tab or a bar; empty otherwise. Appended to the reader's own message.
pub fn separator_note<'a>(fields: impl IntoIterator<Item = &'a str>) -> String {
    let mut fields = fields.into_iter();
    let (Some(only), None) = (fields.next(), fields.next()) else {
        return String::new();
    };
    [(';', "semicolons"), ('\t', "tabs"), ('|', "bars")]
        .iter()
        .find(|(c, _)| only.contains(*c))
        .map(|(_, name)| {
            format!(
                " (the header is one column separated by {name}: separate the columns by commas)"
            )
        })
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::separator_note;

    #[test]
    fn a_header_of_one_field_with_another_separator_is_named() {
        assert!(separator_note(["t_s;motor_torque_Nm"]).contains("semicolons"));
        assert!(separator_note(["t_s\tq"]).contains("tabs"));
        assert!(separator_note(["t_s|q"]).contains("bars"));
        // Several columns, or one plain name: nothing to say.
        assert_eq!(separator_note(["t_s", "a;b"]), "");
        assert_eq!(separator_note(["t_s"]), "");
        assert_eq!(separator_note([]), "");
    }
}
