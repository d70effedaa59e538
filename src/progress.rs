//! The progress hook of long runs: the study and the search report how far they are through
//! a [`Progress`], and whoever runs them decides what to show (the command line draws a bar on
//! a terminal, tests count, the default shows nothing). No terminal code lives here.
//!
//! A run calls [`Progress::start`] once per stage with the stage's label and its total (the
//! number of units it will do, or an upper bound such as an evaluation budget; 0 if unknown),
//! then [`Progress::update`] with the units done so far, never decreasing and never above the
//! total (a stage that ends early says so by its last `done`), and may add a [`Progress::note`]
//! on the unit just done. The hook is `Sync`: a
//! parallel run reports from its worker threads.

/// Receives the progress of a long run (see the module docs).
pub trait Progress: Sync {
    /// A stage labelled `what` begins, of `total` units (0: unknown).
    fn start(&self, what: &str, total: u64) {
        let _ = (what, total);
    }
    /// `done` units of the current stage are finished.
    fn update(&self, done: u64) {
        let _ = done;
    }
    /// A short note on the unit just finished (e.g. the network's key).
    fn note(&self, note: &str) {
        let _ = note;
    }
}

/// The hook that shows nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Progress for Silent {}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    /// Records every call.
    #[derive(Default)]
    struct Record(Mutex<Vec<(String, u64)>>);

    impl Progress for Record {
        fn start(&self, what: &str, total: u64) {
            self.0
                .lock()
                .unwrap()
                .push((format!("start {what}"), total));
        }
        fn update(&self, done: u64) {
            self.0.lock().unwrap().push(("update".into(), done));
        }
    }

    #[test]
    fn the_default_methods_do_nothing_and_a_hook_sees_every_call() {
        let silent: &dyn Progress = &Silent;
        silent.start("x", 3);
        silent.update(1);
        silent.note("n");
        let r = Record::default();
        let hook: &dyn Progress = &r;
        hook.start("stage", 2);
        hook.update(1);
        hook.update(2);
        assert_eq!(
            *r.0.lock().unwrap(),
            [
                ("start stage".to_string(), 2),
                ("update".to_string(), 1),
                ("update".to_string(), 2)
            ]
        );
    }
}
