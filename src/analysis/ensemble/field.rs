//! The displacement field of an ensemble: the kinematic model fitted over each region,
//! with its errors over runs, and the profiles with the model along them.

use super::Ensemble;
use crate::analysis::field::displacement::{DisplacementGrid, ProfilePoint};
use crate::analysis::field::kinematic_fit::{
    fit_kinematic_model, fit_region, model, FieldSample, KinematicFit, DEFAULT_FIT_Y_MIN,
};
use crate::analysis::results::{FitRegion, Measured, RegionFit};

/// Height of the horizontal displacement profile above the tip's initial height, `d_g`.
pub const PROFILE_Y: f64 = 3.0;

/// Half-width of the band of initial positions averaged into a profile, `d_g`.
pub const PROFILE_HALF_WIDTH: f64 = 0.5;

/// Top of the region fitted with the kinematic model, below the pile's top (where the lids
/// and the free surface change the flow), `d_g` above the tip's initial height.
pub const FIT_Y_MAX: f64 = 25.0;

/// Default half-width of the band fit region, in units of the intruder width `D`.
pub const BAND_HALF_WIDTH: f64 = 3.0;

impl Ensemble {
    /// The kinematic model fitted over `region` of the whole ensemble's field.
    pub fn fit(&self, region: FitRegion) -> Option<KinematicFit> {
        fit_kinematic_model(
            &region_samples(&self.grid, region, self.width, self.options.band_half_width),
            self.width,
        )
        .ok()
    }

    /// The kinematic model fitted over the headline region ([`super::AnalysisOptions::fit_region`]).
    pub fn kinematic_fit(&self) -> Option<KinematicFit> {
        self.fit(self.options.fit_region)
    }

    /// The fit over `region` with its errors over runs.
    pub fn region_fit(&self, region: FitRegion) -> RegionFit {
        let fit = self.fit(region);
        let (mut g0s, mut dps) = (Vec::new(), Vec::new());
        // One bootstrap pass fits both parameters on the same resamples.
        crate::analysis::resample::for_each_resample(
            self.runs.len(),
            self.options.bootstrap,
            |drawn| {
                let grid = self.grid.resampled(drawn);
                let samples =
                    region_samples(&grid, region, self.width, self.options.band_half_width);
                if let Ok(f) = fit_kinematic_model(&samples, self.width) {
                    g0s.push(f.gamma_0.value);
                    dps.push(f.d_p.value);
                }
            },
        );
        let over_runs =
            |v: &[f64]| crate::analysis::resample::standard_deviation(v).unwrap_or(f64::NAN);
        RegionFit {
            region,
            gamma_0: Measured::new(fit.map(|f| f.gamma_0), over_runs(&g0s)),
            d_p: Measured::new(fit.map(|f| f.d_p), over_runs(&dps)),
            points: fit.map_or(0, |f| f.n_points),
            residual_rms: fit.map_or(f64::NAN, |f| f.residual_rms),
        }
    }

    /// Profile along the horizontal line `y = PROFILE_Y`.
    pub fn horizontal_profile(&self) -> Vec<ProfilePoint> {
        self.grid.profile_horizontal(PROFILE_Y, PROFILE_HALF_WIDTH)
    }

    /// Profile along the vertical axis `x = 0`.
    pub fn vertical_profile(&self) -> Vec<ProfilePoint> {
        self.grid.profile_vertical(0.0, PROFILE_HALF_WIDTH)
    }

    /// The model of amplitude `gamma_0` and diffusion length `d_p` along the horizontal
    /// profile line, for drawing.
    pub fn model_horizontal(&self, gamma_0: f64, d_p: f64) -> Vec<(f64, f64)> {
        let hw = self.grid.extent().x_max;
        (0..=400)
            .map(|i| {
                let x = -hw + 2.0 * hw * i as f64 / 400.0;
                (x, model(x, PROFILE_Y, self.width, gamma_0, d_p))
            })
            .collect()
    }

    /// The model of amplitude `gamma_0` and diffusion length `d_p` along the vertical axis,
    /// for drawing (above the tip only).
    pub fn model_vertical(&self, gamma_0: f64, d_p: f64) -> Vec<(f64, f64)> {
        (1..=400)
            .map(|i| {
                let y = FIT_Y_MAX * i as f64 / 400.0;
                (y, model(0.0, y, self.width, gamma_0, d_p))
            })
            .collect()
    }
}

/// The field samples of one fit region of `grid`, for an intruder of width `width`
/// (`band_half_width` is the `k` of the band `|x| <= k D`).
pub fn region_samples(
    grid: &DisplacementGrid,
    region: FitRegion,
    width: f64,
    band_half_width: f64,
) -> Vec<FieldSample> {
    let above_tip = fit_region(&grid.samples(), DEFAULT_FIT_Y_MIN, FIT_Y_MAX);
    match region {
        FitRegion::Whole => above_tip,
        FitRegion::Band => {
            let half = band_half_width * width;
            above_tip
                .into_iter()
                .filter(|p| p.x.abs() <= half)
                .collect()
        }
        FitRegion::Profiles => {
            let sample = |x: f64, y: f64, p: &ProfilePoint| FieldSample {
                x,
                y,
                value: p.mean,
                weight: p.count as f64,
            };
            let horizontal = grid.profile_horizontal(PROFILE_Y, PROFILE_HALF_WIDTH);
            let vertical = grid.profile_vertical(0.0, PROFILE_HALF_WIDTH);
            horizontal
                .iter()
                .map(|p| sample(p.pos, PROFILE_Y, p))
                .chain(
                    vertical
                        .iter()
                        .filter(|p| p.pos >= DEFAULT_FIT_Y_MIN && p.pos <= FIT_Y_MAX)
                        .map(|p| sample(0.0, p.pos, p)),
                )
                .collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::field::displacement::Extent;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    #[test]
    fn the_fit_over_each_region_recovers_a_synthetic_field() {
        // Discs on a 0.5 d_g lattice whose displacement is the model's (D = 5, gamma_0 = 8,
        // D_p = 3) with noise of 0.05 d_g, in two runs.
        let (width, g0, dp) = (5.0, 8.0, 3.0);
        let extent = Extent {
            x_min: -30.0,
            x_max: 30.0,
            y_min: -5.0,
            y_max: 30.0,
        };
        let mut grid = DisplacementGrid::new(extent, 1.0).unwrap();
        let mut rng = StdRng::seed_from_u64(3);
        for _ in 0..2 {
            let (mut initial, mut last) = (Vec::new(), Vec::new());
            for i in 0..120 {
                for j in 0..70 {
                    let (x, y) = (-29.75 + 0.5 * i as f64, -4.75 + 0.5 * j as f64);
                    let m = if y > 0.0 {
                        model(x, y, width, g0, dp)
                    } else {
                        0.0
                    };
                    let noise = 0.05 * (rng.random::<f64>() - 0.5) * 12f64.sqrt();
                    initial.push([x as f32, y as f32]);
                    last.push([x as f32, (y + m + noise) as f32]);
                }
            }
            grid.add_run(&initial, &last);
        }
        for region in FitRegion::ALL {
            let samples = region_samples(&grid, region, width, BAND_HALF_WIDTH);
            let fit = fit_kinematic_model(&samples, width).unwrap();
            assert!(
                (fit.gamma_0.value - g0).abs() < 0.02 * g0
                    && (fit.d_p.value - dp).abs() < 0.05 * dp,
                "{region:?}: {fit:?}"
            );
        }
        // The band holds only |x| <= 15, the profiles only the two lines.
        let band = region_samples(&grid, FitRegion::Band, width, BAND_HALF_WIDTH);
        assert!(band.iter().all(|p| p.x.abs() <= 15.0) && band.len() == 30 * 24);
        let profiles = region_samples(&grid, FitRegion::Profiles, width, BAND_HALF_WIDTH);
        assert!(profiles.iter().all(|p| p.x == 0.0 || p.y == PROFILE_Y));
    }
}
