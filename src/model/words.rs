//! The words a person reads for the model's enums. The file's enums
//! ([`Method`], [`Formulation`], [`JointKind`], [`DeviceKind`],
//! [`DriveMode`]) get `name()` and `Display` from their serde names (the
//! `file_words!` declarations of `schema.rs`); [`Channel`], which the file
//! does not name, gets the words `gyroflex check` prints.

use super::build::Channel;
#[cfg(test)]
use super::schema::{DeviceKind, DriveMode, Formulation, JointKind, Method};
use std::fmt;

impl Channel {
    /// Every channel.
    pub const ALL: &'static [Channel] = &[
        Channel::Torque,
        Channel::Servo,
        Channel::Prescribed,
        Channel::Locked,
    ];

    /// The word for this channel: the drive mode that gives it (`torque`,
    /// `servo`, `prescribed`), or `locked` for the motor of a degenerate
    /// device that holds its rate.
    pub fn name(self) -> &'static str {
        match self {
            Channel::Torque => "torque",
            Channel::Servo => "servo",
            Channel::Prescribed => "prescribed",
            Channel::Locked => "locked",
        }
    }
}

impl fmt::Display for Channel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::{de::DeserializeOwned, Serialize};

    /// Every variant serialises to its `name()`, `name()` reads back as the
    /// variant, `Display` prints `name()`, and no two variants share a word.
    fn round_trip<T>(all: &[T], count: usize)
    where
        T: Copy + PartialEq + fmt::Debug + fmt::Display + Serialize + DeserializeOwned,
    {
        assert_eq!(all.len(), count, "{all:?}");
        let mut seen = std::collections::HashSet::new();
        for &v in all {
            let word = v.to_string();
            assert_eq!(serde_json::to_string(&v).unwrap(), format!("\"{word}\""));
            let back: T = serde_json::from_str(&format!("\"{word}\"")).unwrap();
            assert_eq!(back, v);
            assert!(seen.insert(word.clone()), "{word} twice");
            // A word is what the file accepts: lowercase, no Debug text.
            assert_ne!(word, format!("{v:?}"));
            assert!(word
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_'));
        }
    }

    #[test]
    fn file_enums_print_their_serde_words() {
        round_trip(Method::ALL, 3);
        round_trip(Formulation::ALL, 3);
        round_trip(JointKind::ALL, 8);
        round_trip(DeviceKind::ALL, 4);
        round_trip(DriveMode::ALL, 3);
        assert_eq!(DeviceKind::ReactionWheel.name(), "reaction_wheel");
        assert_eq!(Method::Rk4.to_string(), "rk4");
        assert_eq!(Formulation::default().name(), "auto");
    }

    #[test]
    fn channels_print_the_drive_modes_words() {
        assert_eq!(Channel::ALL.len(), 4);
        for d in DriveMode::ALL {
            let c = match d {
                DriveMode::Torque => Channel::Torque,
                DriveMode::Servo => Channel::Servo,
                DriveMode::Prescribed => Channel::Prescribed,
            };
            assert_eq!(c.to_string(), d.name());
        }
        assert_eq!(Channel::Locked.to_string(), "locked");
    }
}
