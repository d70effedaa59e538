//! Comparison tables: cells, differences, missing values and alignment.
//!
//! The paper's values are those of docs/model.md's "Reported results"; "ours" are the starting
//! point's values quoted there, so every expected difference is worked out by hand here.

use shimmy::report::table::{
    CaseRow, CaseTable, Comparison, ComparisonTable, Pair, device_compact,
};
use shimmy::study::device_opt::Device;

/// A spring ∥ damper device (no inerter: b = 0).
fn spring_damper(k: f64, c: f64) -> Option<Device> {
    Some(Device { k, c, b: 0.0 })
}

fn default_row() -> CaseRow {
    CaseRow {
        case: "default".into(),
        psi_peak: Pair::new(0.01468, 0.015),
        t_settle: Pair::new(0.1106, 0.110),
        improvement: Pair::default(),
        device: spring_damper(1.85e5, 7.40e3),
        paper_device: spring_damper(1.85e5, 7.40e3),
    }
}

fn s2_row() -> CaseRow {
    CaseRow {
        case: "S2".into(),
        psi_peak: Pair::new(0.01088, 0.0108),
        t_settle: Pair::new(0.0962, 0.096),
        improvement: Pair::new(25.87, 28.0),
        device: Some(Device {
            k: 2.90e6,
            c: 1.50e4,
            b: 318.71,
        }),
        paper_device: Some(Device {
            k: 2.90e6,
            c: 1.50e4,
            b: 318.71,
        }),
    }
}

/// The whitespace-separated cells of the table line starting with `case`.
fn cells(table: &str, case: &str) -> Vec<String> {
    table
        .lines()
        .find(|l| l.starts_with(case))
        .unwrap_or_else(|| panic!("no row {case} in\n{table}"))
        .split_whitespace()
        .map(str::to_string)
        .collect()
}

#[test]
fn rows_with_differences() {
    let table = CaseTable::new("Table 2")
        .row(default_row())
        .row(s2_row())
        .render();
    // default: Δψ = (0.01468 − 0.015)/0.015 = −2.133 %; Δt = 0.6 ms; no improvement.
    assert_eq!(
        cells(&table, "default"),
        [
            "default", "0.01468", "0.015", "−2.13", "0.1106", "0.110", "+0.6", "–", "–", "1.85e5",
            "7.40e3", "–", "k=1.85e5", "c=7.40e3"
        ]
    );
    // S2: Δψ = 0.00008/0.0108 = +0.741 %; Δt = +0.2 ms; the paper's 28.0 keeps its decimal.
    assert_eq!(
        cells(&table, "S2"),
        [
            "S2", "0.01088", "0.0108", "+0.74", "0.0962", "0.096", "+0.2", "25.87", "28.0",
            "2.90e6", "1.50e4", "318.71", "k=2.90e6", "c=1.50e4", "b=318.71"
        ]
    );
    assert!(table.starts_with("Table 2\n"));
    assert!(
        table.contains("ψ_peak (rad)") && table.contains("Δ (ms)") && table.contains("b (kg m²)")
    );
}

#[test]
fn missing_values_print_a_dash() {
    // Only our numbers: the paper does not report this case; no inerter; no paper device.
    let row = CaseRow {
        psi_peak: Pair::ours(0.0118),
        t_settle: Pair::ours(0.11),
        improvement: Pair::ours(21.333),
        device: spring_damper(9.9996e4, 2.0e4),
        ..CaseRow::new("S1 (unconstrained)")
    };
    let table = CaseTable {
        title: None,
        rows: vec![row],
    }
    .render();
    // 9.9996e4 rounds to 10.00e4 at two decimals, so it is renormalised to 1.00e5.
    assert_eq!(
        cells(&table, "S1"),
        [
            "S1",
            "(unconstrained)",
            "0.01180",
            "–",
            "–",
            "0.1100",
            "–",
            "–",
            "21.33",
            "–",
            "1.00e5",
            "2.00e4",
            "–"
        ]
    );
    // No paper device anywhere: no such column.
    assert!(!table.contains("device, paper"));
    // A row with nothing at all.
    let empty = CaseTable {
        title: None,
        rows: vec![CaseRow::new("x")],
    }
    .render();
    assert_eq!(
        cells(&empty, "x"),
        ["x", "–", "–", "–", "–", "–", "–", "–", "–", "–", "–", "–"]
    );
}

#[test]
fn columns_are_aligned() {
    let table = CaseTable::new("t")
        .row(default_row())
        .row(s2_row())
        .render();
    let lines: Vec<&str> = table.lines().collect();
    // lines: title, group header, header, rule, default, S2, rule, note.
    let header = lines[2];
    // End (in characters) of a whole cell, found with its surrounding blanks (0.110 is also
    // a prefix of 0.1106).
    let end_of = |line: &str, token: &str| -> usize {
        let padded = format!(" {token} ");
        let byte = line
            .find(&padded)
            .unwrap_or_else(|| panic!("{token} not in {line}"))
            + 1
            + token.len();
        line[..byte].chars().count()
    };
    // Right-aligned numbers end where their header ends: the t_settle "paper" column.
    let paper_t_end = {
        let first_paper = header.find("paper").unwrap() + 5;
        let second = header[first_paper..].find("paper").unwrap() + first_paper;
        header[..second + 5].chars().count()
    };
    assert_eq!(end_of(lines[4], "0.110"), paper_t_end);
    assert_eq!(end_of(lines[5], "0.096"), paper_t_end);
    // The rules span the widest line.
    let width = lines[4..6].iter().map(|l| l.chars().count()).max().unwrap();
    assert!(lines[3].chars().count() >= width);
}

#[test]
fn markdown_form() {
    let md = CaseTable::new("Table 3")
        .row(default_row())
        .render_markdown();
    let lines: Vec<&str> = md.lines().collect();
    assert_eq!(lines[0], "**Table 3**");
    // The cells of a row, without the padding that aligns the columns.
    let cells = |line: &str| -> Vec<String> {
        line.trim_matches('|')
            .split('|')
            .map(|c| c.trim().to_string())
            .collect()
    };
    assert_eq!(
        cells(lines[2])[..3],
        ["case", "ψ_peak (rad) ours", "ψ_peak (rad) paper"]
    );
    // The alignment row: the case left (---), the numbers right (---:).
    let rule = cells(lines[3]);
    let dashes = |c: &str| c.len() >= 3 && c.chars().all(|ch| ch == '-');
    assert!(dashes(&rule[0]), "{}", lines[3]);
    assert!(
        rule[1].ends_with(':') && dashes(rule[1].trim_end_matches(':')),
        "{}",
        lines[3]
    );
    assert_eq!(
        cells(lines[4])[..7],
        [
            "default", "0.01468", "0.015", "−2.13", "0.1106", "0.110", "+0.6"
        ]
    );
}

#[test]
fn two_column_comparison() {
    let table = ComparisonTable::new("Other reported numbers")
        .row(Comparison::new(
            "max Λ, default damper",
            "%",
            Pair::new(17.5312, 17.53),
        ))
        .row(Comparison::new(
            "ψ_peak at t_s* = 0.5",
            "rad",
            Pair::new(0.01448, 0.0145),
        ))
        .row(Comparison::new("largest Re λ", "1/s", Pair::ours(-9.03)).significant_digits(2));
    let text = table.render();
    // 17.5312 to 4 significant digits; Δ = 0.0012 to 2 decimals is 0.00; Δ % = 0.0068 % → +0.01.
    assert_eq!(
        cells(&text, "max"),
        [
            "max", "Λ,", "default", "damper", "%", "17.53", "17.53", "0.00", "+0.01"
        ]
    );
    // 0.01448: 4 significant digits; Δ = −0.00002 at 5 decimals; Δ % = −0.138 %.
    assert_eq!(
        cells(&text, "ψ_peak"),
        [
            "ψ_peak",
            "at",
            "t_s*",
            "=",
            "0.5",
            "rad",
            "0.01448",
            "0.0145",
            "−0.00002",
            "−0.14"
        ]
    );
    assert_eq!(
        cells(&text, "largest"),
        ["largest", "Re", "λ", "1/s", "−9.0", "–", "–", "–"]
    );
    assert_eq!(text, table.to_string());
}

#[test]
fn pair_arithmetic() {
    assert_eq!(Pair::new(0.0125, 0.0125).difference(), Some(0.0));
    assert_eq!(Pair::ours(1.0).difference(), None);
    assert_eq!(Pair::paper(1.0).relative_difference_percent(), None);
    assert_eq!(Pair::new(1.0, 0.0).relative_difference_percent(), None);
    assert_eq!(
        Pair::new(1.1, 1.0)
            .relative_difference_percent()
            .map(|d| (d * 1e6).round()),
        Some(1e7)
    );
    assert_eq!(device_compact(None), "–");
}
