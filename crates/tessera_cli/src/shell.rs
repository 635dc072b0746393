//! Quoting for the POSIX shell: the commands Tessera prints for a user to
//! paste (the resume hint) and the scripts it writes (`sweep.sbatch`).

/// `text` as one shell word: unchanged where it holds only characters the
/// shell takes literally, else in single quotes (a quote inside closed,
/// escaped and reopened). Newlines and other control characters stay inside
/// the quotes, where the shell takes them literally too.
///
/// ```ignore
/// assert_eq!(quote("runs/a-1.json"), "runs/a-1.json");
/// assert_eq!(quote("my run"), "'my run'");
/// assert_eq!(quote("it's"), r"'it'\''s'");
/// ```
pub fn quote(text: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "_-./=:,+@%".contains(c);
    if !text.is_empty() && text.chars().all(plain) {
        return text.to_string();
    }
    format!("'{}'", text.replace('\'', r"'\''"))
}

#[cfg(test)]
mod tests {
    use super::quote;

    #[test]
    fn words_that_need_no_quotes_keep_none_and_others_are_quoted_whole() {
        assert_eq!(quote("runs/a-1.json"), "runs/a-1.json");
        assert_eq!(quote("my run"), "'my run'");
        assert_eq!(quote("it's"), r"'it'\''s'");
        assert_eq!(quote(""), "''");
        assert_eq!(quote("a\nrm -rf ~"), "'a\nrm -rf ~'");
        assert_eq!(quote("$(reboot)"), "'$(reboot)'");
    }

    #[test]
    fn the_shell_reads_a_quoted_word_back_as_it_was() {
        for text in ["plain", "two words", "it's", "a\nb", "$(x) `y` \"z\" \\ ;|&<>*?[]{}~#!"] {
            let out = std::process::Command::new("sh").arg("-c").arg(format!("printf %s {}", quote(text))).output();
            let Ok(out) = out else { return };
            assert_eq!(String::from_utf8_lossy(&out.stdout), text);
        }
    }
}
