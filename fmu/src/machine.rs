//! The FMI 2.0 co-simulation state machine: one table (function × state,
//! [`TABLE`]) from the standard's state figure (section 4.2.4), checked
//! in one place, the entry wrapper `with` of `lib.rs`, before the function
//! runs. There is no asynchronous step, so no `stepInProgress` /
//! `stepCanceled`.

/// A state of an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum State {
    Instantiated = 1,
    InitializationMode = 2,
    StepComplete = 4,
    /// After `fmi2DoStep` returned `fmi2Discard`.
    StepFailed = 8,
    Terminated = 16,
    /// After a function returned `fmi2Error`: only getters, `fmi2SetFMUstate`,
    /// `fmi2Reset` and `fmi2FreeInstance` remain.
    Error = 32,
    /// After `fmi2Fatal` (a panic): only `fmi2FreeInstance`.
    Fatal = 64,
}

impl State {
    pub fn from_u8(x: u8) -> Option<State> {
        use State::*;
        [
            Instantiated,
            InitializationMode,
            StepComplete,
            StepFailed,
            Terminated,
            Error,
            Fatal,
        ]
        .into_iter()
        .find(|s| *s as u8 == x)
    }

    pub fn name(self) -> &'static str {
        match self {
            State::Instantiated => "instantiated",
            State::InitializationMode => "initializationMode",
            State::StepComplete => "stepComplete",
            State::StepFailed => "stepFailed",
            State::Terminated => "terminated",
            State::Error => "error",
            State::Fatal => "fatal",
        }
    }
}

/// A set of states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mask(pub u8);

impl Mask {
    pub fn contains(self, s: State) -> bool {
        self.0 & s as u8 != 0
    }
}

/// The entry points that take an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Func {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    FreeInstance,
    Get,
    Set,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
}

/// The columns of [`TABLE`], in the order of the state figure of the
/// FMI 2.0 standard (co-simulation, section 4.2.4). `stepInProgress` and
/// `stepCanceled` are left out: this FMU has no asynchronous step, so it
/// never enters them.
pub const COLUMNS: [State; 7] = [
    State::Instantiated,
    State::InitializationMode,
    State::StepComplete,
    State::StepFailed,
    State::Terminated,
    State::Error,
    State::Fatal,
];

/// The state table: for each function, whether it may be called in each
/// state of [`COLUMNS`]. The `fatal` column is this FMU's: after a caught
/// panic only `fmi2FreeInstance` is accepted.
#[rustfmt::skip]
pub const TABLE: [(Func, [bool; 7]); 21] = {
    use Func::*;
    const X: bool = true;
    const O: bool = false;
    [
        //                          inst  init  sc   sf   term err  fatal
        (SetDebugLogging,          [X,   X,   X,   X,   X,   X,   O]),
        (SetupExperiment,          [X,   O,   O,   O,   O,   O,   O]),
        (EnterInitializationMode,  [X,   O,   O,   O,   O,   O,   O]),
        (ExitInitializationMode,   [O,   X,   O,   O,   O,   O,   O]),
        (Terminate,                [O,   O,   X,   X,   O,   O,   O]),
        (Reset,                    [X,   X,   X,   X,   X,   X,   O]),
        (FreeInstance,             [X,   X,   X,   X,   X,   X,   X]),
        (Get,                      [O,   X,   X,   X,   X,   X,   O]),
        (Set,                      [X,   X,   X,   O,   O,   O,   O]),
        (GetFMUstate,              [X,   X,   X,   X,   X,   O,   O]),
        (SetFMUstate,              [X,   X,   X,   X,   X,   X,   O]),
        (FreeFMUstate,             [X,   X,   X,   X,   X,   X,   O]),
        (SerializedFMUstateSize,   [X,   X,   X,   X,   X,   X,   O]),
        (SerializeFMUstate,        [X,   X,   X,   X,   X,   X,   O]),
        (DeSerializeFMUstate,      [X,   X,   X,   X,   X,   X,   O]),
        (GetDirectionalDerivative, [O,   X,   X,   X,   X,   O,   O]),
        (SetRealInputDerivatives,  [X,   X,   X,   O,   O,   O,   O]),
        (GetRealOutputDerivatives, [O,   O,   X,   X,   X,   O,   O]),
        (DoStep,                   [O,   O,   X,   O,   O,   O,   O]),
        // Only in stepInProgress (an asynchronous step), never entered.
        (CancelStep,               [O,   O,   O,   O,   O,   O,   O]),
        (GetStatus,                [O,   O,   X,   X,   X,   O,   O]),
    ]
};

impl Func {
    /// The function's row of [`TABLE`] (a function missing from it would
    /// be allowed nowhere; a test checks that every one is there).
    pub fn row(self) -> [bool; 7] {
        TABLE
            .iter()
            .find(|(f, _)| *f == self)
            .map_or([false; 7], |&(_, r)| r)
    }

    /// The states in which the function may be called.
    pub fn allowed(self) -> Mask {
        let row = self.row();
        Mask(
            COLUMNS
                .iter()
                .zip(row)
                .filter(|&(_, ok)| ok)
                .fold(0, |m, (s, _)| m | *s as u8),
        )
    }

    /// The state machine's verdict on calling the function in state `s`:
    /// the message to log when it is out of order.
    pub fn check(self, s: State) -> Result<(), String> {
        if self.allowed().contains(s) {
            Ok(())
        } else {
            Err(format!(
                "{} is not allowed in state {}",
                self.name(),
                s.name()
            ))
        }
    }

    pub fn name(self) -> &'static str {
        use Func::*;
        match self {
            SetDebugLogging => "fmi2SetDebugLogging",
            SetupExperiment => "fmi2SetupExperiment",
            EnterInitializationMode => "fmi2EnterInitializationMode",
            ExitInitializationMode => "fmi2ExitInitializationMode",
            Terminate => "fmi2Terminate",
            Reset => "fmi2Reset",
            FreeInstance => "fmi2FreeInstance",
            Get => "fmi2Get*",
            Set => "fmi2Set*",
            GetFMUstate => "fmi2GetFMUstate",
            SetFMUstate => "fmi2SetFMUstate",
            FreeFMUstate => "fmi2FreeFMUstate",
            SerializedFMUstateSize => "fmi2SerializedFMUstateSize",
            SerializeFMUstate => "fmi2SerializeFMUstate",
            DeSerializeFMUstate => "fmi2DeSerializeFMUstate",
            GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            DoStep => "fmi2DoStep",
            CancelStep => "fmi2CancelStep",
            GetStatus => "fmi2Get*Status",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn do_step_only_after_initialization_and_free_always() {
        for s in [
            State::Instantiated,
            State::InitializationMode,
            State::StepFailed,
            State::Terminated,
            State::Error,
            State::Fatal,
        ] {
            assert!(!Func::DoStep.allowed().contains(s), "{s:?}");
            assert!(Func::FreeInstance.allowed().contains(s));
            assert_eq!(State::from_u8(s as u8), Some(s));
        }
        assert!(Func::DoStep.allowed().contains(State::StepComplete));
        assert!(!Func::Reset.allowed().contains(State::Fatal));
        assert!(!Func::Set.allowed().contains(State::Terminated));
    }

    /// The table gives the same sets of states as the bit masks it
    /// replaced (written out here, one per function).
    #[test]
    fn the_table_keeps_the_former_masks() {
        use Func::*;
        let (i, init, sc, sf, t, e, f) = (1, 2, 4, 8, 16, 32, 64);
        let not_fatal = i | init | sc | sf | t | e;
        let expected = [
            (SetDebugLogging, not_fatal),
            (SetupExperiment, i),
            (EnterInitializationMode, i),
            (ExitInitializationMode, init),
            (Terminate, sc | sf),
            (Reset, not_fatal),
            (FreeInstance, not_fatal | f),
            (Get, init | sc | sf | t | e),
            (Set, i | init | sc),
            (GetFMUstate, i | init | sc | sf | t),
            (SetFMUstate, i | init | sc | sf | t | e),
            (FreeFMUstate, not_fatal),
            (SerializedFMUstateSize, not_fatal),
            (SerializeFMUstate, not_fatal),
            (DeSerializeFMUstate, not_fatal),
            (GetDirectionalDerivative, init | sc | sf | t),
            (SetRealInputDerivatives, i | init | sc),
            (GetRealOutputDerivatives, sc | sf | t),
            (DoStep, sc),
            (CancelStep, 0),
            (GetStatus, sc | sf | t),
        ];
        assert_eq!(expected.len(), TABLE.len());
        for ((g, mask), (h, _)) in expected.into_iter().zip(TABLE) {
            assert_eq!(g, h);
            assert_eq!(g.allowed(), Mask(mask), "{g:?}");
        }
    }

    #[test]
    fn check_names_the_function_and_the_state() {
        assert_eq!(Func::DoStep.check(State::StepComplete), Ok(()));
        assert_eq!(
            Func::DoStep.check(State::Instantiated),
            Err("fmi2DoStep is not allowed in state instantiated".into())
        );
        assert_eq!(
            Func::Set.check(State::Error),
            Err("fmi2Set* is not allowed in state error".into())
        );
    }
}
