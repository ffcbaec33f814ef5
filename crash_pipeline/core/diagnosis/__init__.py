"""Model-vs-recording discrepancy analysis: locate, attribute, select, explain.

Pure numpy/scipy: a :class:`DiagnosisData` (the recording, already filtered and integrated) and
the baseline Kelvin parameters in, a :class:`DiagnosisResult` out. No files, no ROS.

Method
------
*Objective.* Every model (baseline and extensions, :mod:`.effects`) is simulated on the data's
time base over the *fit domain* (from up to 200 ms before the stated contact - the pre-trigger
rest - to ``domain_end_s`` after it, so rest phases before and after the crash count), filtered
with the same CFC as the comparison channel (CFC 60, ISO 6487 Annex A, the same routine as the
data) and compared with the recorded CFC 60 acceleration on every ``fs/2000``-th sample.
Residuals are divided by the local noise level sigma(t), so the sum of squares is a chi^2.

*Noise, from the data.* sigma(t)^2 = sigma_rest^2 + sigma_crash(t)^2. ``sigma_rest``: standard
deviation of the CFC 60 acceleration where the car is at rest (pre-trigger beyond the filter's
reach of the contact, and after the pulse). ``sigma_crash(t)``: local RMS (20 ms) of the baseline
residual above 30 Hz, scaled to the whole CFC 60 band by sqrt(100/70) (flat in-band spectrum
assumed). Model errors of a lumped model are smooth (below ~30 Hz), so that band is noise.
The residual samples are correlated: one independent sample per ``1/(2 B)`` = 5 ms (B = 100 Hz,
the CFC 60 band), i.e. ``L`` decimated samples; chi^2 / L is the effective chi^2 and
n_eff = n / L the effective number of samples.

*Locate.* Samples where the smoothed |baseline residual| exceeds ``z_locate`` sigma(t), merged
into windows; each is classified from where it lies and what explains it: pre-impact (before
contact), post-crash drift (after both the data's and the model's pulse), rebound (between
maximum crush and the end of the pulse), timing (the residual is mostly tau * model slope),
size (mostly a scale of the model pulse), shape (neither).

*Attribute.* Each candidate effect is fitted (k, c and its own parameters, output error,
``scipy.optimize.least_squares`` trust-region reflective with bounds; a second start where the
problem is known to be multi-modal). Score: Schwarz/BIC difference against the baseline refit on
the same objective, Delta_IC = Delta chi^2 / L - Delta p ln(n_eff) (> 0: the extra parameters pay
for themselves). Plausibility checks: fit converged, effect parameters off their neutral bound,
parameters determined (standard error from the Jacobian below half the distance to neutral),
the effect's own contribution at least ``min_effect_sigma`` x noise RMS in the domain, and
effect-specific physics (a hardening onset inside the measured crush, a time offset and a
lever arm off their plausibility bounds, an engine gap beyond the crush noted: it then only
rings on its mounts).

*Select.* The best plausible candidate with Delta_IC > ``ic_threshold`` (5, "positive to
strong" on the BIC scale, on top of the BIC's own ln(n_eff) per parameter; on the seeded clean
suite no candidate came within 8 units of it). Then forward steps: each of the next
``max_joint`` plausible candidates above the threshold is fitted jointly with the selection;
it is added only when the joint model beats the current one by ``ic_threshold`` again, removes
at least ``min_share`` (25 %; 50 % on the planar baseline) of what the current selection
leaves above the noise
(chi2_eff - n_eff; a slightly imperfect first model otherwise lets any flexible add-on
"pay"), and every member stays needed (dropping any one costs more than the threshold). A
held-out check (fit on alternate 5 ms blocks - one noise correlation length, so both halves
see every feature of the pulse - score on the others) must confirm the final
model; otherwise the selection is dropped.

*Second opinion.* A sparse (SINDy-style, sequentially thresholded least squares) regression of
the residual barrier force m (a_data - a_model) during contact on candidate terms (x, v, v|v|,
(x - C/2)+, (x - 3C/4)+, x_m - x, 1) is reported, not used for the decision.
"""


from __future__ import annotations

from crash_pipeline.core.diagnosis.data import (
    MISMATCH_KINDS,
    CandidateFit,
    DiagnosisData,
    DiagnosisResult,
    Mismatch,
    Noise,
)
from crash_pipeline.core.diagnosis.explain import describe_params, evidence, explain
from crash_pipeline.core.diagnosis.locate import locate
from crash_pipeline.core.diagnosis.noise import estimate_noise
from crash_pipeline.core.diagnosis.select import diagnose

__all__ = [
    "MISMATCH_KINDS",
    "CandidateFit",
    "DiagnosisData",
    "DiagnosisResult",
    "Mismatch",
    "Noise",
    "describe_params",
    "diagnose",
    "estimate_noise",
    "evidence",
    "explain",
    "locate",
]
