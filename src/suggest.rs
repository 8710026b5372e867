//! "Did you mean ...?" for unknown keys: the closest known key by edit distance.

/// Levenshtein distance between two short strings.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The known key closest to `unknown`, if it is close enough to be a likely typo
/// (distance <= max(1, len / 3)).
pub fn closest<'a>(unknown: &str, known: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let limit = (unknown.chars().count() / 3).max(1);
    known
        .into_iter()
        .map(|k| (edit_distance(unknown, k), k))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, k)| k)
}

/// Append a suggestion to serde's "unknown field `x`, expected one of `a`, `b`" (or
/// "unknown variant") message when one of the expected names is close to `x`.
pub fn with_suggestion(message: &str) -> String {
    for marker in ["unknown field `", "unknown variant `"] {
        if let Some(start) = message.find(marker) {
            let rest = &message[start + marker.len()..];
            let Some(end) = rest.find('`') else { continue };
            let unknown = &rest[..end];
            let expected: Vec<&str> = rest[end + 1..]
                .split('`')
                .enumerate()
                .filter(|(i, _)| i % 2 == 1)
                .map(|(_, s)| s)
                .collect();
            if let Some(k) = closest(unknown, expected.iter().copied()) {
                return format!("{message} (did you mean `{k}`?)");
            }
        }
    }
    message.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_and_suggestions() {
        assert_eq!(edit_distance("mass", "mass"), 0);
        assert_eq!(edit_distance("mas", "mass"), 1);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(closest("intertia", ["inertia", "mass"]), Some("inertia"));
        assert_eq!(closest("zzz", ["inertia", "mass"]), None);
        let m = "unknown field `mas`, expected one of `mass`, `inertia`";
        assert!(with_suggestion(m).ends_with("(did you mean `mass`?)"));
        assert_eq!(with_suggestion("something else"), "something else");
    }
}
