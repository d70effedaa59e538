//! Terminal (and Markdown) tables comparing our numbers with the paper's; the cells are
//! formatted here, the layout (column widths, alignment, the spanning group headers, the rules)
//! is `tabled`'s.
//!
//! [`CaseTable`] is the paper's Tables 2 and 3 with our values beside the paper's: for each case
//! ψ_peak (rad), t_settle (s), the improvement (%) and the device values. The differences are
//! Δψ = (ours − paper) / paper · 100 % (relative, the paper prints ψ_peak to two or three digits)
//! and Δt = (ours − paper) · 1000 ms (absolute, the settling-time constraint is absolute).
//! [`ComparisonTable`] is the same idea for single reported numbers (max Λ, geometry effects).
//! Device values are the study's [`Device`]; b = 0 means no inerter and prints as absent.
//!
//! A missing value (the paper does not report it, or it does not apply) is printed `–`, and so
//! is any difference that needs it. Paper values are printed in their shortest form, so as the
//! paper printed them (give them as the paper's literals, e.g. `0.0125`).
//!
//! ```
//! use shimmy::report::table::{CaseRow, CaseTable, Pair};
//! use shimmy::study::device_opt::Device;
//!
//! let table = CaseTable::new("Table 2: optimisation results").row(CaseRow {
//!     psi_peak: Pair::new(0.01251, 0.0125),
//!     t_settle: Pair::new(0.1044, 0.105),
//!     improvement: Pair::new(16.6, 16.67),
//!     device: Some(Device { k: 1.11e5, c: 1.44e4, b: 0.0 }),
//!     ..CaseRow::new("S1")
//! });
//! println!("{table}");
//! assert!(table.render().contains("−0.6")); // Δt = 0.1044 − 0.105 s = −0.6 ms
//! ```

use crate::study::device_opt::Device;
use std::fmt;
use tabled::builder::Builder;
use tabled::grid::config::Offset;
use tabled::settings::object::{Columns, Rows};
use tabled::settings::style::{HorizontalLine, LineChar};
use tabled::settings::{Alignment, Padding, Span, Style};

/// Our value and the paper's for one quantity; either may be missing.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Pair {
    /// Our value.
    pub ours: Option<f64>,
    /// The paper's value, as printed.
    pub paper: Option<f64>,
}

impl Pair {
    /// Both values present.
    pub fn new(ours: f64, paper: f64) -> Self {
        Pair {
            ours: Some(ours),
            paper: Some(paper),
        }
    }

    /// Only our value (the paper does not report it).
    pub fn ours(ours: f64) -> Self {
        Pair {
            ours: Some(ours),
            paper: None,
        }
    }

    /// Only the paper's value (we did not compute it).
    pub fn paper(paper: f64) -> Self {
        Pair {
            ours: None,
            paper: Some(paper),
        }
    }

    /// ours − paper, if both are present.
    pub fn difference(&self) -> Option<f64> {
        Some(self.ours? - self.paper?)
    }

    /// (ours − paper) / |paper| · 100, if both are present and the paper's value is not zero.
    pub fn relative_difference_percent(&self) -> Option<f64> {
        let (ours, paper) = (self.ours?, self.paper?);
        (paper != 0.0).then(|| (ours - paper) / paper.abs() * 100.0)
    }
}

/// The compact form of a device, e.g. `k=1.85e5 c=7.40e3` (b left out when 0, no inerter);
/// `–` for none.
pub fn device_compact(device: Option<&Device>) -> String {
    device.map_or(MISSING.to_string(), |d| {
        let mut parts = vec![
            format!("k={}", device_value(d.k)),
            format!("c={}", device_value(d.c)),
        ];
        if d.b != 0.0 {
            parts.push(format!("b={}", device_value(d.b)));
        }
        parts.join(" ")
    })
}

/// One case (a row of Table 2 or 3): ours beside the paper's.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseRow {
    /// The case, e.g. `default`, `S1`, `S2†`.
    pub case: String,
    /// Peak torsional yaw ψ_peak, rad.
    pub psi_peak: Pair,
    /// Settling time t_settle, s.
    pub t_settle: Pair,
    /// Improvement of ψ_peak over the default damper, %.
    pub improvement: Pair,
    /// Our device values, if any.
    pub device: Option<Device>,
    /// The paper's device values, if it reports them.
    pub paper_device: Option<Device>,
}

impl CaseRow {
    /// A row with only the case name; fill the fields you have.
    pub fn new(case: impl Into<String>) -> Self {
        CaseRow {
            case: case.into(),
            psi_peak: Pair::default(),
            t_settle: Pair::default(),
            improvement: Pair::default(),
            device: None,
            paper_device: None,
        }
    }
}

/// A table of cases like the paper's Tables 2 and 3.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CaseTable {
    /// A title line above the table, if any.
    pub title: Option<String>,
    /// The rows, in order.
    pub rows: Vec<CaseRow>,
}

impl CaseTable {
    /// A table with a title and no rows.
    pub fn new(title: impl Into<String>) -> Self {
        CaseTable {
            title: Some(title.into()),
            rows: Vec::new(),
        }
    }

    /// Adds a row (for chaining).
    pub fn row(mut self, row: CaseRow) -> Self {
        self.rows.push(row);
        self
    }

    /// The table as aligned plain text for a terminal.
    pub fn render(&self) -> String {
        self.layout().render_text()
    }

    /// The table as a Markdown table (for a README or a report).
    pub fn render_markdown(&self) -> String {
        self.layout().render_markdown()
    }

    fn layout(&self) -> TextTable {
        let show_paper_device = self.rows.iter().any(|r| r.paper_device.is_some());
        let mut columns = vec![
            Column::left("", "case"),
            Column::right("ψ_peak (rad)", "ours"),
            Column::right("ψ_peak (rad)", "paper"),
            Column::right("ψ_peak (rad)", "Δ (%)"),
            Column::right("t_settle (s)", "ours"),
            Column::right("t_settle (s)", "paper"),
            Column::right("t_settle (s)", "Δ (ms)"),
            Column::right("improvement (%)", "ours"),
            Column::right("improvement (%)", "paper"),
            Column::right("device, ours", "k (N m/rad)"),
            Column::right("device, ours", "c (N m s/rad)"),
            Column::right("device, ours", "b (kg m²)"),
        ];
        if show_paper_device {
            columns.push(Column::left("", "device, paper"));
        }
        let rows = self
            .rows
            .iter()
            .map(|r| {
                let mut cells = vec![
                    r.case.clone(),
                    opt(r.psi_peak.ours, |v| format!("{v:.5}")),
                    opt(r.psi_peak.paper, |v| shortest_with(v, 3)),
                    opt(r.psi_peak.relative_difference_percent(), |d| signed(d, 2)),
                    opt(r.t_settle.ours, |v| format!("{v:.4}")),
                    opt(r.t_settle.paper, |v| shortest_with(v, 3)),
                    opt(r.t_settle.difference(), |d| signed(d * 1000.0, 1)),
                    opt(r.improvement.ours, |v| minus(&format!("{v:.2}"))),
                    opt(r.improvement.paper, |v| shortest_with(v, 1)),
                    opt(r.device.map(|d| d.k), device_value),
                    opt(r.device.map(|d| d.c), device_value),
                    opt(r.device.map(|d| d.b).filter(|b| *b != 0.0), device_value),
                ];
                if show_paper_device {
                    cells.push(device_compact(r.paper_device.as_ref()));
                }
                cells
            })
            .collect();
        TextTable {
            title: self.title.clone(),
            columns,
            rows,
            notes: vec![format!(
                "Δ: ours − paper, ψ_peak relative to the paper's, t_settle absolute; \
                 {MISSING}: not reported or not applicable."
            )],
        }
    }
}

impl fmt::Display for CaseTable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render())
    }
}

/// One reported number beside ours, e.g. max Λ = 17.53 %.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// What is compared, e.g. `max Λ (default damper)`.
    pub quantity: String,
    /// Its unit, e.g. `%`, `rad` (empty if none).
    pub unit: String,
    /// Our value and the paper's.
    pub values: Pair,
    /// Significant digits of our value and of the difference (default 4).
    pub significant_digits: usize,
}

impl Comparison {
    /// A comparison with 4 significant digits.
    pub fn new(quantity: impl Into<String>, unit: impl Into<String>, values: Pair) -> Self {
        Comparison {
            quantity: quantity.into(),
            unit: unit.into(),
            values,
            significant_digits: 4,
        }
    }

    /// Sets the significant digits of our value (at least 1).
    pub fn significant_digits(mut self, digits: usize) -> Self {
        self.significant_digits = digits.max(1);
        self
    }
}

/// A two-column comparison (ours, paper) of single reported numbers, with their differences.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ComparisonTable {
    /// A title line above the table, if any.
    pub title: Option<String>,
    /// The rows, in order.
    pub rows: Vec<Comparison>,
}

impl ComparisonTable {
    /// A table with a title and no rows.
    pub fn new(title: impl Into<String>) -> Self {
        ComparisonTable {
            title: Some(title.into()),
            rows: Vec::new(),
        }
    }

    /// Adds a row (for chaining).
    pub fn row(mut self, row: Comparison) -> Self {
        self.rows.push(row);
        self
    }

    /// The table as aligned plain text for a terminal.
    pub fn render(&self) -> String {
        self.layout().render_text()
    }

    /// The table as a Markdown table.
    pub fn render_markdown(&self) -> String {
        self.layout().render_markdown()
    }

    fn layout(&self) -> TextTable {
        let columns = vec![
            Column::left("", "quantity"),
            Column::left("", "unit"),
            Column::right("", "ours"),
            Column::right("", "paper"),
            Column::right("", "Δ"),
            Column::right("", "Δ (%)"),
        ];
        let rows = self
            .rows
            .iter()
            .map(|r| {
                let v = &r.values;
                let digits = r.significant_digits;
                let decimals = v.ours.map_or(2, |o| decimals_for(o, digits));
                vec![
                    r.quantity.clone(),
                    r.unit.clone(),
                    opt(v.ours, |o| significant(o, digits)),
                    opt(v.paper, shortest),
                    opt(v.difference(), |d| signed(d, decimals)),
                    opt(v.relative_difference_percent(), |d| signed(d, 2)),
                ]
            })
            .collect();
        TextTable {
            title: self.title.clone(),
            columns,
            rows,
            notes: vec![format!(
                "Δ: ours − paper; Δ (%) relative to the paper's; {MISSING}: not reported."
            )],
        }
    }
}

impl fmt::Display for ComparisonTable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render())
    }
}

/// Printed for a missing value.
const MISSING: &str = "–";

fn opt(v: Option<f64>, f: impl FnOnce(f64) -> String) -> String {
    v.map_or(MISSING.to_string(), f)
}

/// Typographic minus for negative numbers.
fn minus(s: &str) -> String {
    s.replacen('-', "−", 1)
}

/// The shortest form that reads back to `v` (how the paper's literals were given).
fn shortest(v: f64) -> String {
    minus(&format!("{v}"))
}

/// [`shortest`], padded with zeros to at least `decimals` decimals (the paper prints 0.110 s and
/// 28.0 %).
fn shortest_with(v: f64, decimals: usize) -> String {
    let text = shortest(v);
    if text.contains(['e', 'i', 'N']) {
        return text;
    }
    let have = text.split_once('.').map_or(0, |(_, d)| d.len());
    match (have, text.contains('.')) {
        (h, true) if h < decimals => format!("{text}{}", "0".repeat(decimals - h)),
        (_, false) if decimals > 0 => format!("{text}.{}", "0".repeat(decimals)),
        _ => text,
    }
}

/// A difference with an explicit sign and fixed decimals (`+0.6`, `−2.13`, `0.00` for zero).
fn signed(v: f64, decimals: usize) -> String {
    let text = format!("{v:.decimals$}");
    if text
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        return text.trim_start_matches('-').to_string();
    }
    if v > 0.0 {
        format!("+{text}")
    } else {
        minus(&text)
    }
}

/// Decimals that give `digits` significant digits for `v` (0 for large values).
fn decimals_for(v: f64, digits: usize) -> usize {
    if v == 0.0 {
        return digits.saturating_sub(1);
    }
    let exponent = v.abs().log10().floor() as i64;
    (digits as i64 - 1 - exponent).max(0) as usize
}

/// `v` to `digits` significant digits, plain decimals.
fn significant(v: f64, digits: usize) -> String {
    let decimals = decimals_for(v, digits);
    minus(&format!("{v:.decimals$}"))
}

/// A device value: three significant digits in e-notation from 10³ up (`1.85e5`, `7.40e3`, as
/// the paper prints them), else up to two decimals (`318.71`).
fn device_value(v: f64) -> String {
    let magnitude = v.abs();
    let text = if magnitude >= 1e3 || (magnitude < 1e-2 && v != 0.0) {
        let exponent = magnitude.log10().floor() as i32;
        let mut mantissa = v / 10f64.powi(exponent);
        let mut exponent = exponent;
        // Rounding 9.996 to two decimals gives 10.00: renormalise.
        if (mantissa.abs() * 100.0).round() >= 1000.0 {
            mantissa /= 10.0;
            exponent += 1;
        }
        format!("{mantissa:.2}e{exponent}")
    } else {
        let fixed = format!("{v:.2}");
        fixed
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    };
    minus(&text)
}

/// A column: the group it belongs to (a header spanning adjacent columns of the same group;
/// empty for none), its own header and its alignment.
struct Column {
    group: &'static str,
    header: &'static str,
    right: bool,
}

impl Column {
    fn left(group: &'static str, header: &'static str) -> Self {
        Column {
            group,
            header,
            right: false,
        }
    }

    fn right(group: &'static str, header: &'static str) -> Self {
        Column {
            group,
            header,
            right: true,
        }
    }
}

/// Text cells for `tabled` to lay out, with a title above and notes below.
struct TextTable {
    title: Option<String>,
    columns: Vec<Column>,
    rows: Vec<Vec<String>>,
    notes: Vec<String>,
}

impl TextTable {
    /// Runs of adjacent columns sharing a non-empty group: (group, first column, count).
    fn groups(&self) -> Vec<(&'static str, usize, usize)> {
        let mut spans: Vec<(&'static str, usize, usize)> = Vec::new();
        for (i, c) in self.columns.iter().enumerate() {
            match spans.last_mut() {
                Some((g, start, n)) if *g == c.group && *start + *n == i => *n += 1,
                _ if c.group.is_empty() => {}
                _ => spans.push((c.group, i, 1)),
            }
        }
        spans
    }

    /// Right-aligns the right columns (body and header).
    fn align(&self, table: &mut tabled::Table) {
        for (i, c) in self.columns.iter().enumerate() {
            if c.right {
                table.modify(Columns::one(i), Alignment::right());
            }
        }
    }

    /// Plain text: the group headers centred over their columns, the headers, a rule, the
    /// rows, a rule; columns two spaces apart, the first flush left.
    fn render_text(&self) -> String {
        let groups = self.groups();
        let mut builder = Builder::default();
        if !groups.is_empty() {
            builder.push_record(self.columns.iter().map(|c| c.group));
        }
        builder.push_record(self.columns.iter().map(|c| c.header));
        for row in &self.rows {
            builder.push_record(row.iter().map(String::as_str));
        }
        let head = if groups.is_empty() { 1 } else { 2 };
        let mut table = builder.build();
        table
            .with(
                Style::empty()
                    .horizontals([(head, HorizontalLine::new('─'))])
                    .bottom('─'),
            )
            .with(Padding::new(0, 2, 0, 0))
            .modify(Columns::last(), Padding::zero());
        self.align(&mut table);
        for &(_, start, n) in &groups {
            table.modify((0, start), Span::column(n as isize));
        }
        if !groups.is_empty() {
            table.modify(Rows::first(), Alignment::center());
        }
        let mut out = String::new();
        if let Some(title) = &self.title {
            out.push_str(title);
            out.push('\n');
        }
        out.push_str(&table.to_string());
        out.push('\n');
        for note in &self.notes {
            out.push_str(note);
            out.push('\n');
        }
        out
    }

    /// A Markdown table: one header row (group and header joined), the alignment row
    /// (`---:` for right-aligned columns), the rows (`|` escaped).
    fn render_markdown(&self) -> String {
        let mut builder = Builder::default();
        builder.push_record(self.columns.iter().map(|c| {
            if c.group.is_empty() {
                c.header.to_string()
            } else {
                format!("{} {}", c.group, c.header)
            }
        }));
        for row in &self.rows {
            builder.push_record(row.iter().map(|c| c.replace('|', "\\|")));
        }
        let mut table = builder.build();
        table.with(Style::markdown());
        self.align(&mut table);
        for (i, c) in self.columns.iter().enumerate() {
            if c.right {
                table.modify((1, i), LineChar::horizontal(':', Offset::End(0)));
            }
        }
        let mut out = String::new();
        if let Some(title) = &self.title {
            out.push_str(&format!("**{title}**\n\n"));
        }
        out.push_str(&table.to_string());
        out.push('\n');
        for note in &self.notes {
            out.push_str(&format!("\n{note}\n"));
        }
        out
    }
}
