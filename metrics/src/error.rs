//! The crate's error type: what was wrong, and where in the input it was.

use std::fmt;

/// Where a value sits in the input of the metrics: the frame, and inside it the item and the forecast step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location {
    /// Position of the frame in the slice given to the metrics (0-based; the line of `frames.jsonl` minus 1).
    pub record: usize,
    /// The frame's own `frame` field.
    pub frame: u64,
    /// The item inside the frame, if the value belongs to one.
    pub item: Option<Item>,
    /// The forecast step (index into `forecast`), if the value belongs to one.
    pub step: Option<usize>,
}

/// An item of one frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Item {
    /// The ego pose.
    Ego,
    /// `actors[i]`.
    Actor(usize),
    /// `detections[i]`.
    Detection(usize),
}

impl Location {
    /// The frame itself, at position `record` of the input, with index `frame`.
    pub fn frame(record: usize, frame: u64) -> Self {
        Self { record, frame, item: None, step: None }
    }

    /// The same frame, narrowed to one item.
    pub fn item(self, item: Item) -> Self {
        Self { item: Some(item), ..self }
    }

    /// The same item, narrowed to one forecast step.
    pub fn step(self, step: usize) -> Self {
        Self { step: Some(step), ..self }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "frames[{}] (frame {})", self.record, self.frame)?;
        match self.item {
            None => {}
            Some(Item::Ego) => write!(f, " ego")?,
            Some(Item::Actor(i)) => write!(f, " actors[{i}]")?,
            Some(Item::Detection(i)) => write!(f, " detections[{i}]")?,
        }
        if let Some(s) = self.step {
            write!(f, " forecast[{s}]")?;
        }
        Ok(())
    }
}

/// Everything the metrics refuse to compute from, each naming the place and what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricsError {
    /// A number of a frame record is out of its range (NaN, infinite, non-positive size, ...).
    #[error("{at}: field `{field}` = {value}, expected {expected}")]
    InvalidValue {
        /// Where the value is.
        at: Location,
        /// The field's name as in `frames.jsonl` (`sigma_x`, `box.length`, ...).
        field: &'static str,
        /// The value found.
        value: f64,
        /// What the field must be.
        expected: &'static str,
    },
    /// Frames are not in strictly increasing order of `frame` (or of `t`).
    #[error("{at}: field `{field}` = {value} does not increase on frames[{}]'s {previous}, expected strictly increasing", at.record.saturating_sub(1))]
    FramesOutOfOrder {
        /// The later frame.
        at: Location,
        /// `frame` or `t`.
        field: &'static str,
        /// Its value in this frame.
        value: f64,
        /// Its value in the previous frame.
        previous: f64,
    },
    /// Forecast steps are not in strictly increasing order of `t`.
    #[error(
        "{at}: field `t` = {value} s does not increase on the previous step's {previous} s, expected strictly increasing"
    )]
    StepsOutOfOrder {
        /// The later step.
        at: Location,
        /// Its `t`, seconds.
        value: f64,
        /// The previous step's `t`, seconds.
        previous: f64,
    },
    /// Two actors of one frame share an id, so the future truth of a match would be ambiguous.
    #[error("{at}: actor id `{id}` also used by actors[{first}] of the same frame, expected unique ids")]
    DuplicateActorId {
        /// The second actor with that id.
        at: Location,
        /// The id.
        id: String,
        /// Index of the first actor with that id.
        first: usize,
    },
    /// One sample of the ego outcome input is out of range.
    #[error("ego samples[{sample}]{}: field `{field}` = {value}, expected {expected}", actor.map(|a| format!(" actors[{a}]")).unwrap_or_default())]
    InvalidEgoSample {
        /// Index of the sample.
        sample: usize,
        /// Index of the actor inside the sample, when the value is an actor's.
        actor: Option<usize>,
        /// The field's name.
        field: &'static str,
        /// The value found.
        value: f64,
        /// What the field must be.
        expected: &'static str,
    },
    /// A configuration value is out of its range.
    #[error("configuration: field `{field}` = {value}, expected {expected}")]
    InvalidConfig {
        /// The field's name.
        field: &'static str,
        /// The value found.
        value: f64,
        /// What the field must be.
        expected: &'static str,
    },
    /// Two runs compared item by item do not cover the same frames (the same frame numbers in the same order).
    #[error("the runs cover different frames: {detail}")]
    DifferentFrames {
        /// The first difference found.
        detail: String,
    },
}
