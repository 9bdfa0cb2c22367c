//! Monte Carlo localization on a frozen map (beyond the paper): a robot localizes in a map
//! that SLAM built before, or in a map_server map. Thrun, Burgard and Fox, *Probabilistic
//! Robotics* (2005), §8.3 (MCL), §8.3.5 (augmented MCL: random particles when the
//! measurements get worse than they were, which recovers a kidnapped robot) and Fox (2003),
//! "Adapting the sample set size in particle filters through KLD-sampling".
//!
//! - [`distance_field`]: the map's distance to the nearest occupied cell, computed once
//!   (the map is frozen), and its free cells for the global initialisation.
//! - [`kld`]: how many particles a set spread over `k` histogram bins needs.
//! - [`localizer`]: the filter: odometry motion model, the beam-endpoint likelihood of the
//!   SLAM filter over the distance field, KLD resampling with random injection.

pub mod distance_field;
pub mod kld;
pub mod localizer;

pub use distance_field::DistanceField;
pub use kld::kld_particle_count;
pub use localizer::{Localizer, LocalizerDiagnostics, LocalizerParams, LOCALIZER_FIELDS};
