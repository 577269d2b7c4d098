//! Near-match suggestions for unknown names ("did you mean ...?").
//!
//! Every user-facing "unknown X" error in blocksim (parameter names, functions, block types,
//! ports) should say what would have been valid. This module is the one place that decides what
//! counts as "near", so all messages behave the same way.
//!
//! The distance is the optimal-string-alignment variant of Damerau–Levenshtein (insert, delete,
//! substitute, swap two neighbours), computed on lower-cased characters, so a difference only in
//! case is distance 0 and always the best match. A candidate is suggested when its distance is at
//! most a third of the longer name's length (at least 1 for names of two or more characters), so
//! short names do not drag in every other short name.

/// Up to three candidates close to `name`, best first (ties keep the candidates' order).
///
/// A candidate identical to `name` is not a suggestion and is skipped; duplicates are removed.
pub(crate) fn near_matches<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Vec<String> {
    let target: Vec<char> = name.chars().flat_map(char::to_lowercase).collect();
    let mut scored: Vec<(usize, usize, &'a str)> = Vec::new();
    for (order, cand) in candidates.into_iter().enumerate() {
        if cand == name || scored.iter().any(|(_, _, c)| *c == cand) {
            continue;
        }
        let lower: Vec<char> = cand.chars().flat_map(char::to_lowercase).collect();
        let longest = target.len().max(lower.len());
        let threshold = if longest <= 1 {
            0
        } else {
            (longest / 3).max(1)
        };
        let d = osa_distance(&target, &lower);
        if d <= threshold {
            scored.push((d, order, cand));
        }
    }
    scored.sort_by_key(|&(d, order, _)| (d, order));
    scored
        .into_iter()
        .take(3)
        .map(|(_, _, c)| c.to_string())
        .collect()
}

/// `" (did you mean 'x'?)"`, `" (did you mean 'x' or 'y'?)"`,
/// `" (did you mean 'x', 'y' or 'z'?)"`, or `""` when nothing is close.
///
/// Meant to be appended directly to an error message.
pub fn did_you_mean<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    let m = near_matches(name, candidates);
    let quoted: Vec<String> = m.iter().map(|c| format!("'{c}'")).collect();
    match quoted.as_slice() {
        [] => String::new(),
        [one] => format!(" (did you mean {one}?)"),
        [rest @ .., last] => format!(" (did you mean {} or {last}?)", rest.join(", ")),
    }
}

/// Optimal string alignment distance (Damerau–Levenshtein where no substring is edited twice).
fn osa_distance(a: &[char], b: &[char]) -> usize {
    let (n, m) = (a.len(), b.len());
    // Full table: names are short, and the transposition rule needs row i-2.
    let mut d = vec![vec![0usize; m + 1]; n + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=n {
        for j in 1..=m {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut v = (d[i - 1][j] + 1)
                .min(d[i][j - 1] + 1)
                .min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                v = v.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = v;
        }
    }
    d[n][m]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chars(s: &str) -> Vec<char> {
        s.chars().collect()
    }

    #[test]
    fn distances() {
        assert_eq!(osa_distance(&chars(""), &chars("abc")), 3);
        assert_eq!(osa_distance(&chars("kitten"), &chars("sitting")), 3);
        assert_eq!(osa_distance(&chars("ab"), &chars("ba")), 1);
        assert_eq!(osa_distance(&chars("sqr"), &chars("sqrt")), 1);
    }

    #[test]
    fn suggestions() {
        assert_eq!(near_matches("Kx", ["Km", "Ks", "Td"]), vec!["Km", "Ks"]);
        assert_eq!(near_matches("sqr", ["exp", "sqrt", "sin"]), vec!["sqrt"]);
        // Case-only difference beats a one-letter typo even when listed later.
        assert_eq!(near_matches("km", ["kn", "Km"]), vec!["Km", "kn"]);
        // Single letters do not suggest other single letters.
        assert!(near_matches("x", ["a", "b"]).is_empty());
        assert_eq!(near_matches("x", ["X"]), vec!["X"]);
        assert!(near_matches("alpha", ["Td", "To"]).is_empty());
        assert_eq!(
            near_matches("alpah", ["alpha0", "alpha"]),
            vec!["alpha", "alpha0"]
        );
        // At most three, identical and duplicate candidates skipped.
        assert_eq!(
            near_matches("ab", ["ab", "ac", "ac", "ad", "ae", "af"]),
            vec!["ac", "ad", "ae"]
        );
    }

    #[test]
    fn messages() {
        assert_eq!(did_you_mean("zz", ["Km"]), "");
        assert_eq!(did_you_mean("sqr", ["sqrt"]), " (did you mean 'sqrt'?)");
        assert_eq!(
            did_you_mean("Kx", ["Km", "Ks"]),
            " (did you mean 'Km' or 'Ks'?)"
        );
        assert_eq!(
            did_you_mean("Kx", ["Km", "Ks", "Kd"]),
            " (did you mean 'Km', 'Ks' or 'Kd'?)"
        );
    }
}
