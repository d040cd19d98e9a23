//! A running part's state as bytes (a controller's
//! [`crate::controller::Controller::save_state`], the metrics', the co-simulation's): serde
//! values in postcard's compact binary form, every number bit for bit (NaN and infinities
//! too, which a text form would lose), so that a run that loads them goes on exactly. A leaf.

use anyhow::{Context, Result};

/// `value` as bytes; `None` if it cannot be written (a serde impl that refuses).
pub fn encode<T: serde::Serialize>(value: &T) -> Option<Vec<u8>> {
    postcard::to_stdvec(value).ok()
}

/// The value [`encode`] wrote; an error naming `what` (the FIPM's state, ...) if the bytes
/// are not one (another part's, or cut short), or if any are left over.
pub fn decode<T: serde::de::DeserializeOwned>(bytes: &[u8], what: &str) -> Result<T> {
    let (value, rest) = postcard::take_from_bytes(bytes)
        .with_context(|| format!("the saved {what} is not one of this build's"))?;
    anyhow::ensure!(
        rest.is_empty(),
        "the saved {what} is not one of this build's ({} bytes left over)",
        rest.len()
    );
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_come_back_bit_for_bit() {
        let v = (
            f64::NAN,
            -0.0_f64,
            f64::INFINITY,
            0.1_f64 + 0.2,
            Some(1e-300_f64),
        );
        let back: (f64, f64, f64, f64, Option<f64>) =
            decode(&encode(&v).unwrap(), "test value").unwrap();
        assert_eq!(back.0.to_bits(), v.0.to_bits());
        assert_eq!(back.1.to_bits(), v.1.to_bits());
        assert_eq!(back.2, v.2);
        assert_eq!(back.3.to_bits(), v.3.to_bits());
        assert_eq!(back.4, v.4);
    }

    #[test]
    fn other_bytes_are_refused() {
        let bytes = encode(&(1.0_f64, 2.0_f64)).unwrap();
        assert!(
            decode::<(f64, f64, f64)>(&bytes, "pair").is_err(),
            "cut short"
        );
        assert!(decode::<f64>(&bytes, "pair").is_err(), "left over");
    }
}
