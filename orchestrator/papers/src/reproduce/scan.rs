//! The source scan behind the type-level guarantee of [`super::verdict`]: no paper module
//! names a verdict's outcome, and no string literal in them carries a number that is neither a
//! reference (Fig. 6, eq. 15, joint 2, a signal name) nor one of the paper's printed values
//! listed in [`PRINTED`] with where the paper prints it. Every other number in a claim's text
//! is formatted from the run or the model it describes.

/// The paper modules, as compiled (the scan reads the text the crate is built from).
const SOURCES: [(&str, &str); 4] = [
    ("p000.rs", include_str!("p000.rs")),
    ("p001.rs", include_str!("p001.rs")),
    ("p002.rs", include_str!("p002.rs")),
    ("p003.rs", include_str!("p003.rs")),
];

/// Numbers the claims quote from the papers (their statements and printed values), each as the
/// text around it in the literal and where the paper prints it. A literal number that is not a
/// reference must be one of these.
const PRINTED: [(&str, &str); 20] = [
    (
        "about 30 %",
        "paper 000 sec. 4: \"constant, but large overshoot of 30%\"",
    ),
    (
        "F(s) = 1/(0.5 s + 1)",
        "paper 000 sec. 4, the prefilter \"F(s) = 1/(0.5s + 1)\"",
    ),
    (
        "t = 10 s",
        "paper 001 sec. IV, Fig. 5: the unit load from t = 10 s",
    ),
    (
        "t = 2 s",
        "paper 001 sec. IV, Fig. 6: the unit load at t = 2 s",
    ),
    ("For λ = 0.1", "paper 001 sec. IV, Fig. 6: λ = 0.1"),
    ("Disturbance 0.3 from 3 s", "paper 002 sec. 4, Fig. 3"),
    (
        "disturbance 0.3 from 3 s",
        "paper 002 sec. 4, Fig. 3 (the figure's title)",
    ),
    ("Gain ×2, ×4, ×8", "paper 002 sec. 4, Fig. 5a"),
    (
        "gain ×2, ×4, ×8",
        "paper 002 sec. 4, Fig. 5a (the figure's title)",
    ),
    ("Delay 0.05, 0.1, 0.2 s", "paper 002 sec. 4, Fig. 5b"),
    (
        "delay 0.05, 0.1, 0.2 s",
        "paper 002 sec. 4, Fig. 5b (the figure's title)",
    ),
    (
        "tolerates 0.1 s",
        "paper 002 sec. 4, Fig. 5b: \"can tolerate delay for 0.1s\"",
    ),
    ("Time constant ×0.3, ×1.5, ×4", "paper 002 sec. 4, Fig. 5c"),
    (
        "time constant ×0.3, ×1.5, ×4",
        "paper 002 sec. 4, Fig. 5c (the figure's title)",
    ),
    (
        "Gain ×2 with delay 0.05, 0.1, 0.25 s",
        "paper 002 sec. 4, Fig. 5d",
    ),
    (
        "gain ×2 with delay 0.05, 0.1, 0.25 s",
        "paper 002 sec. 4, Fig. 5d (the figure's title)",
    ),
    (
        "Reference 0.27 m, 30 % disturbance from 5 s",
        "paper 002 sec. 5, Fig. 9",
    ),
    (
        "greater than 6 s",
        "paper 003 sec. 3, Fig. 6: \"greater than 6 seconds\"",
    ),
    (
        "less than 200 ms",
        "paper 003 sec. 3, Fig. 6: \"less than 200 ms\"",
    ),
    (
        "With a 2 g mass",
        "paper 003 sec. 3, Fig. 8: \"a weight of 2 grams was attached\"",
    ),
];

/// Words after which a number is a reference, not a value (Fig. 6, eq. 15, joint 2, …).
const REFERENCES: [&str; 18] = [
    "Fig.", "Figs.", "eq.", "eqs.", "Table", "sec.", "paper", "Paper", "mode", "joint", "joints",
    "Joint", "Joints", "coil", "coil-", "Coil", "order", "Mode",
];

/// Fixed explanations whose digits are not values: formulas and names.
const FORMULAS: [&str; 9] = [
    "(1 − 1/m)",
    "(1/m)/s²",
    "1/m",
    "1/N²",
    "1/s",
    "C(0)",
    "q = 0",
    "show as 0",
    "s^-",
];

/// One string literal of a source: its line and text.
struct Literal {
    line: usize,
    text: String,
}

/// The string literals of `src` up to its tests (`#[cfg(test)]`), comments and chars skipped.
fn literals(src: &str) -> Vec<Literal> {
    let src = src.split("#[cfg(test)]").next().unwrap_or(src);
    let chars: Vec<char> = src.chars().collect();
    let (mut out, mut i, mut line) = (Vec::new(), 0, 1);
    while i < chars.len() {
        let c = chars[i];
        match c {
            '\n' => line += 1,
            '/' if chars.get(i + 1) == Some(&'/') => {
                while i < chars.len() && chars[i] != '\n' {
                    i += 1;
                }
                continue;
            }
            '\'' if chars.get(i + 2) == Some(&'\'') => i += 2,
            '\'' if chars.get(i + 1) == Some(&'\\') => {
                while i + 1 < chars.len() && chars[i + 1] != '\'' {
                    i += 1;
                }
                i += 1;
            }
            '"' => {
                let start = line;
                let mut text = String::new();
                i += 1;
                while i < chars.len() && chars[i] != '"' {
                    match chars[i] {
                        '\\' if chars.get(i + 1) == Some(&'\n') => {
                            // A continuation: the newline and the next line's indent vanish.
                            i += 1;
                            line += 1;
                            while chars.get(i + 1).is_some_and(|c| c.is_whitespace()) {
                                i += 1;
                                if chars[i] == '\n' {
                                    line += 1;
                                }
                            }
                        }
                        '\\' => {
                            text.push(chars[i + 1]);
                            i += 1;
                        }
                        '\n' => {
                            line += 1;
                            text.push('\n');
                        }
                        other => text.push(other),
                    }
                    i += 1;
                }
                out.push(Literal { line: start, text });
            }
            _ => {}
        }
        i += 1;
    }
    out
}

/// The numbers of `text` that are values: outside format placeholders, not part of a name
/// (`q1`, `003_fig6`), not after a reference word, not in a formula or a printed value.
fn values(text: &str) -> Vec<String> {
    let mut masked = text.to_owned();
    for allowed in PRINTED.iter().map(|p| p.0).chain(FORMULAS) {
        masked = masked.replace(allowed, &" ".repeat(allowed.len()));
    }
    let chars: Vec<char> = masked.chars().collect();
    let (mut out, mut depth, mut i) = (Vec::new(), 0usize, 0);
    while i < chars.len() {
        match chars[i] {
            '{' => depth += 1,
            '}' => depth = depth.saturating_sub(1),
            c if c.is_ascii_digit() && depth == 0 => {
                let start = i;
                while i + 1 < chars.len()
                    && (chars[i + 1].is_ascii_digit()
                        || (chars[i + 1] == '.'
                            && chars.get(i + 2).is_some_and(char::is_ascii_digit)))
                {
                    i += 1;
                }
                let before: String = chars[..start].iter().collect();
                let glued =
                    start > 0 && (chars[start - 1].is_alphanumeric() || chars[start - 1] == '_');
                let trimmed = before.trim_end();
                // "Figs. 6–7", "joints 1 / 2 / 3", "joints 2 and 3": a reference's further
                // numbers.
                let listed =
                    trimmed.ends_with('–') || trimmed.ends_with('/') || trimmed.ends_with(" and");
                let reference = REFERENCES.iter().any(|w| trimmed.ends_with(w));
                if !(glued || reference || (listed && !out_is_value(trimmed))) {
                    out.push(chars[start..=i].iter().collect());
                }
            }
            _ => {}
        }
        i += 1;
    }
    out
}

/// Whether the number before a list separator was a value (then the list's numbers are values
/// too): it is when the text before it does not end in a reference.
fn out_is_value(before_separator: &str) -> bool {
    let head = before_separator
        .trim_end_matches(" and")
        .trim_end_matches(['–', '/'])
        .trim_end()
        .trim_end_matches(|c: char| c.is_ascii_digit() || c == ' ' || c == '/');
    !REFERENCES.iter().any(|w| head.trim_end().ends_with(w))
}

#[test]
fn no_claim_is_written_by_hand() {
    let mut found = Vec::new();
    for (file, src) in SOURCES {
        let code = src.split("#[cfg(test)]").next().unwrap_or(src);
        for (n, l) in code.lines().enumerate() {
            let line = l.split("//").next().unwrap_or("");
            for word in [
                "Verdict::Holds",
                "Verdict::DoesNotHold",
                "Verdict::NotComparable",
                "Outcome::",
                "Verdict(",
                "Check(",
            ] {
                if line.contains(word) {
                    found.push(format!("{file}:{}: {word} written by hand", n + 1));
                }
            }
        }
        // A literal without a space is a name (a paper's or a figure's id, a file, a signal or
        // an override path), not a text.
        for lit in literals(src).iter().filter(|l| l.text.contains(' ')) {
            for v in values(&lit.text) {
                found.push(format!(
                    "{file}:{}: the number {v} is written into the text \"{}\"",
                    lit.line, lit.text
                ));
            }
        }
    }
    assert!(
        found.is_empty(),
        "format these from the run they describe, or list a printed value in PRINTED with its \
         place in the paper:\n{}",
        found.join("\n")
    );
}

#[test]
fn the_scan_finds_a_literal_number_and_passes_references() {
    assert_eq!(values("it settled in about 0.5 s"), ["0.5"]);
    assert_eq!(values("mode 2 at 110.6 Hz"), ["110.6"]);
    assert!(values("Fig. 6, eq. 15, joints 1 / 2 / 3, plant.q1, {:.2} s, {x:.1}").is_empty());
    assert_eq!(values("ratio 0.26 / 0.3"), ["0.26", "0.3"]);
    let lits = literals("let a = \"x 1.5 \\\n   y\"; // \"2.5\"\nlet c = '\"';");
    assert_eq!(lits.len(), 1);
    assert_eq!(lits[0].text, "x 1.5 y");
}
