//! The rail pair a train runs on.

use crate::error::{Error, Result};
use crate::modal::ModalBridge;

/// The two rails a train runs on, by index in [`ModalBridge::rails`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Track {
    pub left: usize,
    pub right: usize,
    /// Fraction of each axle load carried by the left rail (0.5 = shared equally).
    pub left_share: f64,
}

impl Track {
    /// A track whose two rails are the given rail lines, loads shared equally.
    pub fn new(left: usize, right: usize) -> Self {
        Track {
            left,
            right,
            left_share: 0.5,
        }
    }

    /// Checks the rail indices and the share against `bridge`; `what` names the track in the
    /// error (e.g. "track", "train HSLM-A1 track").
    pub(crate) fn validate(&self, bridge: &ModalBridge, what: &str) -> Result<()> {
        let n = bridge.rails().len();
        for (name, i) in [("left rail", self.left), ("right rail", self.right)] {
            if i >= n {
                return Err(Error::invalid(
                    format!("{what} {name}"),
                    i,
                    format!("the bridge has {n} rail lines"),
                ));
            }
        }
        if !(0.0..=1.0).contains(&self.left_share) {
            return Err(Error::invalid(
                format!("{what} left_share"),
                self.left_share,
                "must be in [0, 1]",
            ));
        }
        Ok(())
    }

    /// Start and end of the loaded length (m): the span of both rails.
    pub fn extent(&self, bridge: &ModalBridge) -> (f64, f64) {
        let (l, r) = (&bridge.rails()[self.left], &bridge.rails()[self.right]);
        (l.x_start().min(r.x_start()), l.x_end().max(r.x_end()))
    }
}
