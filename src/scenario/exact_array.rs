//! Serde helpers for the scenario's fixed-length arrays (q0, friction, the disturbance's
//! amplitudes, ...): serde's own `[f64; N]` reads the first N entries of a longer array and
//! ignores the rest, so `q = [1, 0, 0, 7]` would be taken as `[1, 0, 0]`. These reject any
//! length but N, naming it.

use serde::de::{Deserializer, Error};
use serde::Deserialize;

/// Exactly N numbers.
pub(crate) fn exact<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    <[f64; N]>::try_from(v.as_slice()).map_err(|_| {
        D::Error::invalid_length(
            v.len(),
            &format!("an array of exactly {N} numbers").as_str(),
        )
    })
}

/// Absent, or exactly N numbers (use with `#[serde(default)]`).
pub(crate) fn optional<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<[f64; N]>, D::Error> {
    exact::<D, N>(d).map(Some)
}

#[cfg(test)]
mod tests {
    use serde::Deserialize;

    #[derive(Debug, Deserialize)]
    struct Probe {
        #[serde(deserialize_with = "super::exact")]
        q: [f64; 3],
        #[serde(default, deserialize_with = "super::optional")]
        f: Option<[f64; 2]>,
    }

    fn parse(text: &str) -> Result<Probe, String> {
        toml::from_str(text).map_err(|e| e.to_string())
    }

    #[test]
    fn exact_lengths_only() {
        let p = parse("q = [1, 2, 3]").unwrap();
        assert_eq!(p.q, [1.0, 2.0, 3.0]);
        assert_eq!(p.f, None);
        assert_eq!(
            parse("q = [1, 2, 3]\nf = [4, 5]").unwrap().f,
            Some([4.0, 5.0])
        );
        for bad in [
            "q = [1, 2, 3, 7]",
            "q = [1, 2]",
            "q = [1, 2, 3]\nf = [1, 2, 3]",
        ] {
            let e = parse(bad).unwrap_err();
            assert!(e.contains("exactly"), "{bad}: {e}");
        }
    }
}
