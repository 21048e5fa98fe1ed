//! Signal processing shared by simulated and measured flights: zero-phase band-pass
//! filtering (2nd-order Butterworth sections from the `biquad` crate, run forwards then
//! backwards as `filtfilt` does) and the frequency of an oscillation from its zero crossings.

use biquad::{Biquad, Coefficients, DirectForm2Transposed, ToHertz, Type, Q_BUTTERWORTH_F64};

/// `x` sampled at `fs` Hz, keeping `lo`..`hi` Hz: a high-pass at `lo` and a low-pass at `hi`,
/// each forwards and backwards. The mean is removed first so the start-up transient is small.
/// A band edge at or above Nyquist is skipped.
pub fn band_pass(x: &[f64], fs: f64, lo: f64, hi: f64) -> Vec<f64> {
    filtfilt(x, fs, &[(Type::HighPass, lo), (Type::LowPass, hi)]).0
}

/// `x` below `hi` Hz, forwards and backwards (zero phase), keeping its mean.
pub fn low_pass(x: &[f64], fs: f64, hi: f64) -> Vec<f64> {
    let (y, mean) = filtfilt(x, fs, &[(Type::LowPass, hi)]);
    y.into_iter().map(|v| v + mean).collect()
}

/// `x` less its mean through each (kind, corner) section forwards then backwards; returns
/// the result and the mean removed.
fn filtfilt(x: &[f64], fs: f64, sections: &[(Type<f64>, f64)]) -> (Vec<f64>, f64) {
    if x.is_empty() {
        return (Vec::new(), 0.0);
    }
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let mut y: Vec<f64> = x.iter().map(|v| v - mean).collect();
    for (kind, f0) in sections {
        let Ok(c) = Coefficients::<f64>::from_params(*kind, fs.hz(), f0.hz(), Q_BUTTERWORTH_F64)
        else {
            continue;
        };
        for _ in 0..2 {
            let mut f = DirectForm2Transposed::<f64>::new(c);
            for v in y.iter_mut() {
                *v = f.run(*v);
            }
            y.reverse();
        }
    }
    (y, mean)
}

/// The mean rate of the events at the times `t`, per second: the intervals between the first
/// and the last over their span (a record's sampling rate; the beats from their maxima).
/// None with fewer than two times or no span.
pub fn rate(t: &[f64]) -> Option<f64> {
    match t {
        [first, .., last] if last > first => Some((t.len() - 1) as f64 / (last - first)),
        _ => None,
    }
}

/// Frequency of an oscillation about zero: half the number of sign changes per second,
/// between the first and the last crossing. NaN with fewer than three crossings.
pub fn zero_crossing_frequency(t: &[f64], x: &[f64]) -> f64 {
    let crossings: Vec<f64> = t
        .windows(2)
        .zip(x.windows(2))
        .filter(|(_, v)| v[0] != 0.0 && v[0].signum() != v[1].signum())
        .map(|(t, v)| t[0] + (t[1] - t[0]) * v[0] / (v[0] - v[1]))
        .collect();
    if crossings.len() < 3 {
        return f64::NAN;
    }
    0.5 * rate(&crossings).unwrap_or(f64::NAN)
}

/// The least-squares parabola x(t) = c0 + c1 (t - tc) + c2 (t - tc)^2 through the samples:
/// [c0, c1, c2], so the value, the rate and half the second derivative at `tc`. None with
/// fewer than three samples or all at one time.
pub fn parabola(t: &[f64], x: &[f64], tc: f64) -> Option<[f64; 3]> {
    if t.len() < 3 {
        return None;
    }
    let rows = t.iter().zip(x).map(|(t, x)| {
        let d = t - tc;
        ([1.0, d, d * d], *x)
    });
    least_squares3(rows)
}

/// The least-squares coefficients c of y = c . r over the rows (r, y), by the normal
/// equations; None where they are singular.
pub fn least_squares3(rows: impl Iterator<Item = ([f64; 3], f64)>) -> Option<[f64; 3]> {
    let mut normal = nalgebra::Matrix3::<f64>::zeros();
    let mut rhs = nalgebra::Vector3::<f64>::zeros();
    for (r, y) in rows {
        let row = nalgebra::Vector3::from(r);
        normal += row * row.transpose();
        rhs += row * y;
    }
    normal.lu().solve(&rhs).map(|c| [c[0], c[1], c[2]])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rate_counts_intervals_over_the_span() {
        // Uneven intervals: 4 of them over 0.5 s.
        assert_eq!(rate(&[1.0, 1.1, 1.3, 1.35, 1.5]), Some(8.0));
        for degenerate in [&[][..], &[2.0], &[2.0, 2.0], &[2.0, 1.0]] {
            assert_eq!(rate(degenerate), None, "{degenerate:?}");
        }
    }

    #[test]
    fn band_pass_keeps_the_band_and_removes_the_rest() {
        let fs = 500.0;
        let t: Vec<f64> = (0..2500).map(|i| i as f64 / fs).collect();
        let tau = std::f64::consts::TAU;
        let rms = |v: &[f64]| (v[500..2000].iter().map(|x| x * x).sum::<f64>() / 1500.0).sqrt();
        for (f, keep) in [(0.5, false), (8.0, true), (60.0, false)] {
            let x: Vec<f64> = t.iter().map(|t| (tau * f * t).sin()).collect();
            let y = band_pass(&x, fs, 4.0, 20.0);
            let gain = rms(&y) / rms(&x);
            assert_eq!(gain > 0.7, keep, "{f} Hz: gain {gain}");
        }
        let x: Vec<f64> = t.iter().map(|t| (tau * 7.3 * t).sin()).collect();
        let f = zero_crossing_frequency(&t, &band_pass(&x, fs, 4.0, 20.0));
        assert!((f - 7.3).abs() < 0.02, "{f}");
    }
}
