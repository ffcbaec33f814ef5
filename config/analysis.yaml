# Analysis settings of crash_pipeline (SAE J211 Appendix C channel classes; seed Appendix C).
# Override by copying this file and passing --config, or by editing it in place.
channel_class:
  integration: 180          # CFC for velocity / dynamic crush (SAE J211: integration)
  total_vehicle: 60         # CFC for total-vehicle comparison (model vs data)
  component: 600            # CFC for component analysis (spectra shown up to here)
contact:
  threshold_g: 1.0          # detection threshold when contact_time_s is absent
analysis_window:            # a longer record is cropped to this span around the event (the
  before_s: 1.0             # contact_time_s parameter, else the strongest 10 ms of |a_x|):
  after_s: 4.0              # memory then does not grow with the record's length
event_window_s: 0.25        # evaluation window after contact (ISO/TS 18571, RMSE, plots)
pulse_fit:
  gaussian_terms: 8         # seed 4.2.3 used eight (MATLAB gauss8)
  polynomial_degree: 9
