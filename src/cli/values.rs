//! The typed values of the command-line options, parsed by clap: a bad value is a clap error
//! (exit code 2) whose one line names the option and the value as given, e.g.
//! `error: --speed-range '-5:5' is not A:B with 0 < A < B (two positive speeds in m/s)`.
//!
//! What needs a model (a `--vary` name, the paper's `--second-peak` bound) is checked later,
//! by the command, against the model the options made.

use crate::gear::Layout;
use crate::study::device_opt::Vary;
use crate::study::experiment::BandReference;
use clap::builder::{PossibleValue, TypedValueParser};
use clap::error::ErrorKind;
use clap::{Arg, Command, ValueEnum};
use std::ffi::OsStr;

/// A clap value parser from a function of the option's name (`--band-ref`) and the value's
/// text, whose error is the whole message: clap prints it as `error: <message>` with its help
/// hint.
#[derive(Clone, Copy)]
pub struct Checked<T>(pub fn(&str, &str) -> Result<T, String>);

impl<T: Clone + Send + Sync + 'static> TypedValueParser for Checked<T> {
    type Value = T;

    fn parse_ref(&self, cmd: &Command, arg: Option<&Arg>, value: &OsStr) -> Result<T, clap::Error> {
        let option = arg
            .and_then(Arg::get_long)
            .map_or_else(|| "the value".to_string(), |l| format!("--{l}"));
        let fail = |message: String| {
            clap::Error::raw(ErrorKind::ValueValidation, message + "\n").format(&mut cmd.clone())
        };
        let text = value
            .to_str()
            .ok_or_else(|| fail(format!("{option} '{}' is not UTF-8", value.display())))?;
        (self.0)(&option, text).map_err(fail)
    }
}

/// The layouts by their command-line names (`default`, `s1`, `s2`), with the help `--help`
/// lists for each.
impl ValueEnum for Layout {
    fn value_variants<'a>() -> &'a [Self] {
        &Layout::ALL
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        let help = match self {
            Layout::Default => {
                "The default shimmy damper (spring ∥ damper, k = 1.85e5, c = 7.40e3)"
            }
            Layout::S1 => "Spring ∥ damper",
            Layout::S2 => "Spring ∥ damper ∥ inerter",
        };
        Some(PossibleValue::new(self.name()).help(help))
    }
}

/// `--band-ref`: the reference amplitude of the settling band, with the text as given (a
/// search's manifest records it).
#[derive(Debug, Clone, PartialEq)]
pub struct BandRef {
    /// The option's text.
    pub text: String,
    /// What it stands for.
    pub reference: BandReference,
}

/// Parses `--band-ref`: `paper`, `computed` or a positive amplitude in rad.
pub fn band_ref(option: &str, text: &str) -> Result<BandRef, String> {
    let reference = match text {
        "paper" => BandReference::Paper,
        "computed" => BandReference::ComputedDefault,
        other => match other.parse::<f64>() {
            Ok(v) if v.is_finite() && v > 0.0 => BandReference::Value(v),
            _ => {
                return Err(format!(
                    "{option} '{other}' is neither 'paper', 'computed' nor a positive amplitude in rad"
                ));
            }
        },
    };
    Ok(BandRef {
        text: text.to_string(),
        reference,
    })
}

/// `--second-peak`: the paper's bound (the option given bare) or a bound in rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SecondPeak {
    /// The second peak of the paper's † device on this gear.
    Paper,
    /// A positive amplitude (rad).
    Bound(f64),
}

/// Parses `--second-peak`: `paper` or a positive amplitude in rad.
pub fn second_peak(option: &str, text: &str) -> Result<SecondPeak, String> {
    if text == "paper" {
        return Ok(SecondPeak::Paper);
    }
    match text.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(SecondPeak::Bound(x)),
        _ => Err(format!(
            "{option} '{text}' is not a positive amplitude in rad"
        )),
    }
}

/// A speed range `A:B` (m/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedRange {
    /// The lower end A.
    pub lo: f64,
    /// The upper end B.
    pub hi: f64,
}

/// Two numbers `A:B` (blanks around each ignored).
fn pair(text: &str) -> Option<(f64, f64)> {
    let (a, b) = text.split_once(':')?;
    Some((a.trim().parse().ok()?, b.trim().parse().ok()?))
}

/// Parses a scanned `--speed-range`: `A:B` with 0 < A < B, B finite.
pub fn speed_range(option: &str, text: &str) -> Result<SpeedRange, String> {
    match pair(text) {
        Some((lo, hi)) if lo > 0.0 && lo < hi && hi.is_finite() => Ok(SpeedRange { lo, hi }),
        _ => Err(format!(
            "{option} '{text}' is not A:B with 0 < A < B (two positive speeds in m/s)"
        )),
    }
}

/// Parses `--speed-range` as two numbers `A:B` only; the robust problem's own checks (its
/// speed limits) judge their values and name them.
pub fn speed_pair(option: &str, text: &str) -> Result<SpeedRange, String> {
    pair(text)
        .map(|(lo, hi)| SpeedRange { lo, hi })
        .ok_or_else(|| format!("{option} '{text}' is not A:B with two speeds in m/s"))
}

/// Parses `--vary NAME=LO:HI` with 0 < LO < HI; the name is checked against the model later.
pub fn vary(option: &str, text: &str) -> Result<Vary, String> {
    let bad = || format!("{option} '{text}' is not NAME=LO:HI with 0 < LO < HI");
    let (name, range) = text.split_once('=').ok_or_else(bad)?;
    let name = name.trim();
    match pair(range) {
        Some((lo, hi)) if !name.is_empty() && lo > 0.0 && lo < hi && hi.is_finite() => Ok(Vary {
            name: name.to_string(),
            lo,
            hi,
        }),
        _ => Err(bad()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_parse_and_bad_ones_name_option_and_value() {
        assert_eq!(
            band_ref("--band-ref", "0.02").map(|b| b.reference),
            Ok(BandReference::Value(0.02))
        );
        assert_eq!(
            band_ref("--band-ref", "-1").unwrap_err(),
            "--band-ref '-1' is neither 'paper', 'computed' nor a positive amplitude in rad"
        );
        assert_eq!(
            speed_range("--speed-range", " 1 : 150 "),
            Ok(SpeedRange { lo: 1.0, hi: 150.0 })
        );
        for bad in ["100:10", "0:10", "1:inf", "5", "a:b"] {
            let e = speed_range("--speed-range", bad).unwrap_err();
            assert!(e.starts_with(&format!("--speed-range '{bad}' ")), "{e}");
        }
        // The robust range takes any two numbers; its settings judge them.
        assert!(speed_pair("--speed-range", "80:5").is_ok());
        assert!(speed_pair("--speed-range", "5").is_err());
        assert_eq!(second_peak("--second-peak", "paper"), Ok(SecondPeak::Paper));
        assert!(second_peak("--second-peak", "0").is_err());
        let v = vary("--vary", "c = 1e2:1e4").unwrap();
        assert_eq!((v.name.as_str(), v.lo, v.hi), ("c", 1e2, 1e4));
        assert_eq!(
            vary("--vary", "c=5:1").unwrap_err(),
            "--vary 'c=5:1' is not NAME=LO:HI with 0 < LO < HI"
        );
        assert!(vary("--vary", "=1:2").is_err());
    }
}
