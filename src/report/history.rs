//! A time history: a time grid and named signals sampled on it.

/// An error building a [`TimeHistory`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HistoryError {
    /// A signal's length differs from the time grid's.
    #[error("signal '{name}' has {found} samples but the time grid has {expected}")]
    LengthMismatch {
        /// The signal.
        name: String,
        /// Samples in the time grid.
        expected: usize,
        /// Samples in the signal.
        found: usize,
    },
    /// A time or a sample that is NaN or infinite.
    #[error("{what} at sample {index} is not finite ({value})")]
    NonFinite {
        /// `"time"` or `"signal 'name'"`.
        what: String,
        /// 0-based sample index.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// The time grid decreases somewhere.
    #[error("time decreases at sample {index} ({previous} s then {value} s)")]
    TimeDecreasing {
        /// 0-based index of the later sample.
        index: usize,
        /// The earlier time.
        previous: f64,
        /// The later, smaller time.
        value: f64,
    },
    /// Two signals with the same name.
    #[error("signal '{name}' is given twice")]
    DuplicateName {
        /// The name.
        name: String,
    },
    /// A signal with an empty name, or one named `t` (the time column).
    #[error("signal name '{name}' is not allowed (empty, or 't', the time column)")]
    BadName {
        /// The name.
        name: String,
    },
}

/// Signals sampled on one time grid (t in seconds), each with a name (a CSV column, a legend
/// entry). Every value is finite and time never decreases: checked when the data go in.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeHistory {
    t: Vec<f64>,
    signals: Vec<(String, Vec<f64>)>,
}

impl TimeHistory {
    /// A history with the time grid `t` (seconds) and no signals yet.
    pub fn new(t: Vec<f64>) -> Result<Self, HistoryError> {
        check_finite("time", &t)?;
        if let Some(i) = t.windows(2).position(|w| w[1] < w[0]) {
            return Err(HistoryError::TimeDecreasing {
                index: i + 1,
                previous: t[i],
                value: t[i + 1],
            });
        }
        Ok(TimeHistory {
            t,
            signals: Vec::new(),
        })
    }

    /// Adds a signal sampled on the time grid.
    pub fn push(&mut self, name: impl Into<String>, values: Vec<f64>) -> Result<(), HistoryError> {
        let name = name.into();
        if name.is_empty() || name == "t" {
            return Err(HistoryError::BadName { name });
        }
        if self.signals.iter().any(|(n, _)| *n == name) {
            return Err(HistoryError::DuplicateName { name });
        }
        if values.len() != self.t.len() {
            return Err(HistoryError::LengthMismatch {
                name,
                expected: self.t.len(),
                found: values.len(),
            });
        }
        check_finite(&format!("signal '{name}'"), &values)?;
        self.signals.push((name, values));
        Ok(())
    }

    /// [`push`](Self::push) for chaining.
    pub fn with(mut self, name: impl Into<String>, values: Vec<f64>) -> Result<Self, HistoryError> {
        self.push(name, values)?;
        Ok(self)
    }

    /// The time grid, seconds.
    pub fn t(&self) -> &[f64] {
        &self.t
    }

    /// The signals, `(name, samples)`, in the order they were added.
    pub fn signals(&self) -> &[(String, Vec<f64>)] {
        &self.signals
    }

    /// The samples of the signal called `name`, if any.
    pub fn signal(&self, name: &str) -> Option<&[f64]> {
        self.signals
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

fn check_finite(what: &str, values: &[f64]) -> Result<(), HistoryError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(HistoryError::NonFinite {
            what: what.to_string(),
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}
