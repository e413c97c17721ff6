//! Nash certificate.
