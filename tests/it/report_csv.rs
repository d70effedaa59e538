//! Time histories and their CSV form: exact text, round trips, and every error.

use shimmy::report::csv::{self, CsvError};
use shimmy::report::{HistoryError, TimeHistory};

fn history() -> TimeHistory {
    TimeHistory::new(vec![0.0, 0.0005, 0.001])
        .unwrap()
        .with("psi", vec![0.0, 1.25e-4, -3.5e-7])
        .unwrap()
        .with("v1", vec![0.1, 0.2, 0.3])
        .unwrap()
}

#[test]
fn exact_text() {
    // Written by hand: shortest round-trip decimals, scientific notation below 1e-5.
    let expected = "t,psi,v1\n0,0,0.1\n0.0005,0.000125,0.2\n0.001,-3.5e-7,0.3\n";
    assert_eq!(csv::to_string(&history()), expected);
}

#[test]
fn any_writer() {
    let mut buf: Vec<u8> = Vec::new();
    csv::write(&history(), &mut buf).unwrap();
    assert!(buf.starts_with(b"t,psi,v1\n"));
}

#[test]
fn round_trip_is_bit_exact() {
    // Values with long or extreme decimal expansions.
    let awkward = vec![
        0.1 + 0.2,
        1.0 / 3.0,
        -2.0f64.sqrt(),
        1e-300,
        -4.9e-324,
        1.7976931348623157e308,
        123456789.12345679,
        6.02214076e23,
    ];
    let t: Vec<f64> = (0..awkward.len()).map(|i| i as f64 * 0.1).collect();
    let h = TimeHistory::new(t)
        .unwrap()
        .with("a, \"quoted\" name", awkward.clone())
        .unwrap();
    let text = csv::to_string(&h);
    assert!(text.starts_with("t,\"a, \"\"quoted\"\" name\"\n"), "{text}");
    let back = csv::parse(&text).unwrap();
    assert_eq!(back, h);
    // Independently of our parser: split the data rows and parse with `str::parse`.
    let column: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
        .collect();
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&column), bits(&awkward));
}

#[test]
fn file_round_trip() {
    let path = std::env::temp_dir().join(format!("shimmy-report-{}.csv", std::process::id()));
    csv::write_file(&history(), &path).unwrap();
    let back = csv::read_file(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    assert_eq!(back, history());
    let missing = std::env::temp_dir()
        .join("shimmy-no-such-dir")
        .join("x.csv");
    let err = csv::write_file(&history(), &missing).unwrap_err();
    assert!(
        matches!(
            err,
            CsvError::Io {
                action: "write",
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().starts_with("cannot write '"), "{err}");
}

#[test]
fn parse_errors_name_the_line() {
    let err = csv::parse("").unwrap_err();
    assert!(matches!(err, CsvError::Parse { line: 1, .. }), "{err:?}");
    let err = csv::parse("time,psi\n0,1\n").unwrap_err();
    assert_eq!(
        err.to_string(),
        "line 1: the first column must be 't', found 'time'"
    );
    let err = csv::parse("t,psi\n0,1\n0.1,x\n").unwrap_err();
    assert_eq!(err.to_string(), "line 3: 'x' is not a number");
    let err = csv::parse("t,psi\n0,1,2\n").unwrap_err();
    assert_eq!(err.to_string(), "line 2: 3 fields, the header has 2");
    let err = csv::parse("t,\"psi\n").unwrap_err();
    assert!(matches!(err, CsvError::Parse { line: 1, .. }), "{err:?}");
    // Valid CSV but not a valid history: time goes back.
    let err = csv::parse("t,psi\n0.2,1\n0.1,1\n").unwrap_err();
    assert!(
        matches!(
            err,
            CsvError::History(HistoryError::TimeDecreasing { index: 1, .. })
        ),
        "{err:?}"
    );
}

#[test]
fn history_rejects_bad_data() {
    let t = vec![0.0, 0.1, 0.2];
    let mut h = TimeHistory::new(t.clone()).unwrap();
    assert_eq!(
        h.push("psi", vec![0.0, 1.0]),
        Err(HistoryError::LengthMismatch {
            name: "psi".into(),
            expected: 3,
            found: 2
        })
    );
    let err = h.push("psi", vec![0.0, f64::NAN, 1.0]).unwrap_err();
    assert!(
        matches!(&err, HistoryError::NonFinite { index: 1, .. }),
        "{err:?}"
    );
    assert_eq!(
        err.to_string(),
        "signal 'psi' at sample 1 is not finite (NaN)"
    );
    h.push("psi", vec![0.0; 3]).unwrap();
    assert_eq!(
        h.push("psi", vec![0.0; 3]),
        Err(HistoryError::DuplicateName { name: "psi".into() })
    );
    assert_eq!(
        h.push("t", vec![0.0; 3]),
        Err(HistoryError::BadName { name: "t".into() })
    );
    assert_eq!(
        h.push("", vec![0.0; 3]),
        Err(HistoryError::BadName { name: "".into() })
    );
    let err = TimeHistory::new(vec![0.0, f64::INFINITY]).unwrap_err();
    assert_eq!(err.to_string(), "time at sample 1 is not finite (inf)");
    assert!(
        TimeHistory::new(vec![0.0, 0.0, 0.1]).is_ok(),
        "equal times are allowed"
    );
    assert_eq!(h.signal("psi"), Some(&[0.0, 0.0, 0.0][..]));
    assert_eq!(h.signal("eta"), None);
    assert_eq!((h.len(), h.is_empty()), (3, false));
}
