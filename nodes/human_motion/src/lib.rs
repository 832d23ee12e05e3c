//! Human motion.
