//! The one "did you mean" of the workspace: the known names nearest to a mistyped one, used by
//! spec validation and the `model!` macro (through [`crate::error`] and the parser's unknown
//! element), the generated models' parameter setters ([`crate::runtime`]) and the command
//! line's parameter reader.
//!
//! Nearness is the optimal-string-alignment distance (edits and adjacent transpositions,
//! `strsim::osa_distance`) between the lower-cased names. A known name qualifies if that
//! distance is at most max(1, len / 3) (len in characters of the mistyped name) and no other
//! known name is nearer, or if one name is a case-insensitive prefix of the other and the
//! shorter has at least three characters (a completion, e.g. `I_psi` for `I_psi_tot`).
//! Ranking: a case-only match first, then completions, then by distance, ties in the order
//! the names were given; at most [`MAX_SUGGESTIONS`].

/// At most this many names are suggested.
pub const MAX_SUGGESTIONS: usize = 3;

/// The known names nearest to `name` (see the module docs); `name` itself is never
/// suggested.
pub fn suggest<I, S>(name: &str, known: I) -> Vec<String>
where
    I: IntoIterator<Item = S>,
    S: AsRef<str>,
{
    let lower = name.to_lowercase();
    let len = lower.chars().count();
    let threshold = (len / 3).max(1);
    let is_prefix = |candidate: &str| {
        let shorter = len.min(candidate.chars().count());
        shorter >= 3
            && candidate
                .chars()
                .take(shorter)
                .eq(lower.chars().take(shorter))
    };
    // (distance, completion, position, name)
    let mut scored: Vec<(usize, bool, usize, String)> = known
        .into_iter()
        .enumerate()
        .filter_map(|(i, k)| {
            let k = k.as_ref();
            if k == name {
                return None;
            }
            let candidate = k.to_lowercase();
            let distance = strsim::osa_distance(&lower, &candidate);
            let prefix = is_prefix(&candidate);
            (distance <= threshold || prefix).then(|| (distance, prefix, i, k.to_string()))
        })
        .collect();
    let nearest = scored.iter().map(|s| s.0).min().unwrap_or(0);
    scored.retain(|&(d, prefix, _, _)| d == nearest || prefix);
    scored.sort_by_key(|&(d, prefix, i, _)| (d != 0, !prefix, d, i));
    scored
        .into_iter()
        .take(MAX_SUGGESTIONS)
        .map(|(_, _, _, k)| k)
        .collect()
}

/// `; did you mean `a` or `b`?` for suggestions (empty for none): the tail of a message.
pub fn did_you_mean(suggestions: &[String]) -> String {
    if suggestions.is_empty() {
        return String::new();
    }
    let quoted: Vec<String> = suggestions.iter().map(|s| format!("`{s}`")).collect();
    format!("; did you mean {}?", quoted.join(" or "))
}

#[cfg(test)]
mod tests {
    use super::*;

    const KNOWN: [&str; 8] = [
        "I_psi_tot",
        "I_phi",
        "c_psi",
        "k_psi",
        "k_phi",
        "sigma",
        "tau1",
        "C_Fa",
    ];

    #[test]
    fn near_names_case_and_completions() {
        assert_eq!(suggest("k_pis", KNOWN), ["k_psi"]);
        assert_eq!(suggest("sigam", KNOWN), ["sigma"]);
        assert_eq!(suggest("SIGMA", KNOWN), ["sigma"]);
        assert_eq!(suggest("tua1", KNOWN), ["tau1"]);
        assert_eq!(suggest("c_fa", KNOWN), ["C_Fa"]);
        // Completions first, then the nearest by distance.
        assert_eq!(suggest("I_psi", KNOWN), ["I_psi_tot", "I_phi", "c_psi"]);
        assert!(suggest("zzzzzz", KNOWN).is_empty());
        assert!(suggest("", KNOWN).is_empty() || suggest("", KNOWN).len() <= MAX_SUGGESTIONS);
        assert!(!suggest("k_psi", KNOWN).contains(&"k_psi".to_string()));
    }

    #[test]
    fn message_tail() {
        assert_eq!(did_you_mean(&[]), "");
        assert_eq!(did_you_mean(&["q".into()]), "; did you mean `q`?");
        assert_eq!(
            did_you_mean(&["a".into(), "b".into()]),
            "; did you mean `a` or `b`?"
        );
    }

    #[test]
    fn long_and_odd_names_stay_bounded() {
        let long = "x".repeat(10_000);
        assert!(suggest(&long, KNOWN).is_empty());
        assert_eq!(suggest("ψ", ["ψ1", "ab"]), ["ψ1"]);
    }
}
