# Every file here must be refused: exit code 2, a message with every `expect` string (case-
# insensitive), no traceback, nothing written. cmd: sweep (default) or tune. args: extra
# command-line arguments; OUT_FILE stands for an existing regular file.
unknown_top_key.yaml: {expect: ["nmae", "did you mean 'name'", ":1:"]}
unknown_axis_param.yaml: {expect: ["axes.vehicle.paylod", "did you mean 'vehicle.payload'"]}
unknown_base_param.yaml: {expect: ["base.vehicle.mass", "unknown parameter"]}
unknown_controller.yaml: {expect: ["controllers[1].controller", "one of", "lqr"]}
unknown_controller_key.yaml: {expect: ["controllers[0].gain", "unknown key"]}
unknown_loop.yaml: {expect: ["controllers[0].loop", "digital", "filtered"]}
unknown_mass_law.yaml: {expect: ["controllers[0].mass", "adaptive", "ilc"]}
unknown_road.yaml: {expect: ["model.road", "cobbles", "bump_hole"]}
unknown_model_key.yaml: {expect: ["model.t_stop", "unknown key"]}
unknown_metric.yaml: {expect: ["metrics[0]", "e_max", "e_max_after_2s"]}
unknown_axis_kind.yaml: {expect: ["axes.vehicle.payload.range", "unknown key", "linspace"]}
wrong_type_chunk_size.yaml: {expect: ["chunk_size", "an integer", "'four'"]}
wrong_type_axis_value.yaml: {expect: ["axes.vehicle.payload.values", "a number", "'heavy'"]}
wrong_type_axes_list.yaml: {expect: ["axes", "mapping", "a list"]}
wrong_type_name.yaml: {expect: ["name", "non-empty string"]}
wrong_type_bool_value.yaml: {expect: ["base.vehicle.payload", "a number", "a boolean true"]}
wrong_type_base_list.yaml: {expect: ["base", "mapping of parameters"]}
negative_payload.yaml: {expect: ["axes.vehicle.payload", ">= 0", "got -5"]}
zero_tyre_stiffness.yaml: {expect: ["base.vehicle.kt", "> 0", "got 0"]}
nan_stiffness.yaml: {expect: ["base.vehicle.ks", "nan"]}
infinite_gain.yaml: {expect: ["axes.gains.kp", "infinite"]}
negative_t_end.yaml: {expect: ["model.t_end", "(0, 3600]", "-1"]}
coarse_dt_save.yaml: {expect: ["model.dt_save", "0.005", "0.01"]}
switch_not_binary.yaml: {expect: ["base.disturbance.constant.on", "0 or 1"]}
switch_written_yes.yaml: {expect: ["base.disturbance.harmonic.on", "a number", "'yes'"]}
zero_mass_ratio.yaml: {expect: ["afc.mass0_ratio", "> 0"]}
negative_bound.yaml: {expect: ["axes.bounds.suspension_travel", "> 0", "-0.1"]}
empty_axis.yaml: {expect: ["axes.vehicle.payload", "empty"]}
linspace_zero_num.yaml: {expect: ["axes.vehicle.payload.linspace", "num must be 1 to", "got 0"]}
logspace_from_zero.yaml: {expect: ["axes.gains.kp.logspace", "> 0"]}
inverted_sample_range.yaml: {expect: ["samples.ranges.vehicle.payload", "low must be below high"]}
zero_samples.yaml: {expect: ["samples.n", ">= 1"]}
negative_sample_seed.yaml: {expect: ["samples.seed", ">= 0"]}
axes_and_samples.yaml: {expect: ["samples", "not both"]}
zero_chunk_size.yaml: {expect: ["chunk_size", ">= 1"]}
ideal_loop_with_lag_later.yaml: {expect: ["axes.actuator.tau", "scenario 1", "actuator.tau=0.01", "controller 'afc_ideal'", "lag"]}
ideal_loop_with_saturation_base.yaml: {expect: ["base.actuator.f_max", "scenario 0", "saturation"]}
ideal_loop_lag_in_controller_base.yaml: {expect: ["controllers[0].base.actuator.tau", "lag"]}
mass_clamp_inverted_later.yaml: {expect: ["axes.afc.mass_max", "scenario 1", "afc.mass_max=100", "mass_min must be below"]}
mass_clamp_inverted_in_draws.yaml: {expect: ["samples.ranges.afc.mass_min", "scenario", "mass_min must be below"]}
h_min_over_h_max_later.yaml: {expect: ["axes.solver.h_min", "scenario 1", "solver.h_min=0.01", "h_max"]}
trajectory_index_out_of_range.yaml: {expect: ["trajectories.scenarios[0]", "99999", "2 scenario(s)"]}
trajectory_worst_negative.yaml: {expect: ["trajectories.worst.n", "-1"]}
plot_axis_not_swept.yaml: {expect: ["plot.x", "gains.kp", "vehicle.payload"]}
duplicate_labels.yaml: {expect: ["controllers", "unique"]}
duplicate_top_key.yaml: {expect: ["metrics", "duplicate key", ":6:", "line 5"]}
duplicate_nested_key.yaml: {expect: ["axes.vehicle.payload", "duplicate key", ":6:", "line 5"]}
anchor_and_alias.yaml: {expect: [":3:", "anchor &b", "not supported"]}
billion_laughs.yaml: {expect: [":1:", "anchor &a", "not supported"]}
python_tag.yaml: {expect: ["yaml", "python/object"]}
two_documents.yaml: {expect: [":5:", "yaml", "another document"]}
yaml_syntax.yaml: {expect: ["yaml syntax error"]}
not_a_mapping.yaml: {expect: ["must be a mapping"]}
empty.yaml: {expect: ["empty"]}
only_comments.yaml: {expect: ["empty"]}
binary.yaml: {expect: ["binary", "nul"]}
latin1.yaml: {expect: ["not utf-8", "0xe9"]}
a_directory.yaml: {expect: ["a_directory.yaml", "is a directory"]}
no_such_file.yaml: {expect: ["no such file"]}
huge_grid.yaml: {expect: ["axes", "10,000,000,000 scenarios", "limit", "samples:", "coarser grid", "--force"]}
huge_samples.yaml: {expect: ["samples.n", "100,000,000 scenarios", "--force"]}
valid_for_out_is_file.yaml: {args: ["--out", "OUT_FILE"], expect: ["--out", "existing file"]}
valid_for_bad_chunk_arg.yaml: {args: ["--chunk-size", "0"], expect: ["--chunk-size", ">= 1"]}
tune_unknown_gain.yaml: {cmd: tune, expect: ["tune.A", "cannot tune", "kp, kd, ka"]}
tune_duplicate_gain.yaml: {cmd: tune, expect: ["tune.kd", "duplicate key", "line 4"]}
tune_inverted_bounds.yaml: {cmd: tune, expect: ["tune.kp.bounds", "0 < low < high"]}
tune_init_outside_bounds.yaml: {cmd: tune, expect: ["tune.kp.init", "outside bounds"]}
tune_unknown_weight.yaml: {cmd: tune, expect: ["objective.weights.comfort", "one of"]}
tune_batch_too_big.yaml: {cmd: tune, expect: ["batch", "4097", "4096"]}
tune_ideal_loop_with_lag.yaml: {cmd: tune, expect: ["base.actuator.tau", "scenario 0", "lag"]}
tune_clamp_inverted_later.yaml: {cmd: tune, expect: ["batch.axes.afc.mass_max", "scenario 1", "mass_min must be below"]}
tune_negative_steps.yaml: {cmd: tune, expect: ["optimizer", "steps >= 1"]}
tune_valid_for_out_is_file.yaml: {cmd: tune, args: ["--out", "OUT_FILE"], expect: ["--out", "existing file"]}
deep_nesting.yaml: {expect: [":2:", "nested more than 16 levels"]}
huge_t_end.yaml: {expect: ["model.t_end", "3600", "1000000000"]}
tiny_dt_save.yaml: {expect: ["model.dt_save", "1e-05", "1e-12"]}
huge_max_steps.yaml: {expect: ["model.max_steps", "100,000,000"]}
huge_axis.yaml: {expect: ["axes.vehicle.payload.linspace", "num must be 1 to 10,000,000", "100000000000"]}
overflowing_number.yaml: {expect: ["axes.vehicle.payload", "infinite"]}
nan_threshold.yaml: {expect: ["plot.threshold.value", "finite"]}
tune_infinite_learning_rate.yaml: {cmd: tune, expect: ["optimizer.learning_rate", "finite", "inf"]}
infinite_sample_range.yaml: {expect: ["samples.ranges.afc.mass_min", "finite", "-inf"]}
base_file_missing.yaml: {expect: ["no_such_gains.yaml", "no such file"]}
base_file_bad_content.yaml: {expect: ["included_gains_bad.yaml.txt", "base.gains.kx", "unknown parameter"]}
included_gains_bad.yaml.txt: {expect: ["included_gains_bad.yaml.txt", "name: must be a non-empty string"]}  # read alone: no name
road_class_unknown.yaml: {expect: ["axes.disturbance.road.class.values[1]", "one of a, b, c", "'q'"]}
road_class_linspace.yaml: {expect: ["axes.disturbance.road.class.linspace", "labels", "values:"]}
road_class_and_gd0.yaml: {expect: ["axes.disturbance.road.class", "not both"]}
road_class_drawn.yaml: {expect: ["samples.ranges.disturbance.road.class", "cannot be drawn"]}
road_seed_fraction.yaml: {expect: ["axes.disturbance.road.seed", "an integer from 0 to 16,777,215", "1.5"]}
road_seed_too_big.yaml: {expect: ["base.disturbance.road.seed", "16,777,215", "2e+07"]}
road_speed_zero.yaml: {expect: ["axes.disturbance.road.speed", "> 0", "got 0"]}
road_negative_gd0.yaml: {expect: ["base.disturbance.road.gd0", ">= 0"]}
ride_metric_on_bump.yaml: {expect: ["metrics[0]", "aw is a ride metric", "iso8608", "model.ride"]}
ride_window_after_end.yaml: {expect: ["ride window", "before t_end"]}
ride_flag_not_bool.yaml: {expect: ["model.ride", "true or false", "'yes'"]}
road_lines_on_bump.yaml: {expect: ["model.road_lines", "iso8608 only"]}
tyre_unilateral_two.yaml: {expect: ["base.tyre.unilateral", "0 or 1"]}
stops_negative_gap.yaml: {expect: ["axes.stops.gap", "> 0", "-0.1"]}
outer_on_pd.yaml: {expect: ["controllers[0].outer", "outer law under afc", "controller: pid"]}
outer_unknown.yaml: {expect: ["controllers[0].outer", "lqr", "pd, pid, lqi"]}
ideal_loop_with_accel_bias.yaml: {expect: ["base.sensors.accel_bias", "cannot honour an accelerometer"]}
slew_without_lag.yaml: {expect: ["axes.actuator.slew", "needs actuator.tau > 0"]}
sensor_scale_minus_one.yaml: {expect: ["base.sensors.accel_scale", "> -1", "got -1"]}
sensor_bandwidth_too_high.yaml: {expect: ["axes.sensors.bandwidth", "<= 200", "500"]}
delay_not_a_switch.yaml: {expect: ["base.afc.delay", "0 or 1"]}
sensor_seed_fraction.yaml: {expect: ["axes.sensors.seed", "an integer from 0", "2.5"]}
negative_noise.yaml: {expect: ["axes.sensors.position_noise", ">= 0", "-0.001"]}
actuator_bandwidth_zero.yaml: {expect: ["axes.actuator.bandwidth", "> 0", "got 0"]}
lqi_zero_integral_weight.yaml: {expect: ["base.gains.q5", "> 0", "got 0"]}
tune_ki_for_pd.yaml: {cmd: tune, expect: ["tune.ki", "cannot tune 'ki'", "kp, kd, ka"]}
tune_ru_for_lqi.yaml: {cmd: tune, expect: ["tune.ru", "cannot tune 'ru'", "q1, q2, q3, q4, q5"]}
tune_outer_on_pid.yaml: {cmd: tune, expect: ["outer", "outer law under afc"]}
linear_sweep_with_trajectories.yaml: {expect: ["trajectories", "only for linear metrics", "no time integration"]}
sine_road_negative_freq.yaml: {expect: ["axes.disturbance.road.freq", "> 0", "-2"]}
ilc_trials_missing.yaml: {cmd: ilc, expect: ["trials", "needs trials: J", "1 to 1000"]}
ilc_trials_zero.yaml: {cmd: ilc, expect: ["trials", "must be 1 to 1000", "got 0"]}
ilc_trials_fraction.yaml: {cmd: ilc, expect: ["trials", "an integer", "2.5"]}
ilc_continuous_mass.yaml: {cmd: ilc, expect: ["controllers[0].mass", "must be ilc-trial", "afcjax.sweep"]}
ilc_pd_controller.yaml: {cmd: ilc, expect: ["controllers[0].controller", "must be afc", "'pd'"]}
ilc_ideal_loop.yaml: {cmd: ilc, expect: ["controllers[0].loop", "'ideal' is refused", "filtered or sampled"]}
ilc_gamma_over_one.yaml: {cmd: ilc, expect: ["axes.trial.gamma", "from 0 to 1", "1.5"]}
ilc_f_q_too_high.yaml: {cmd: ilc, expect: ["base.trial.f_Q", "<= 50", "80"]}
ilc_window_after_end.yaml: {cmd: ilc, expect: ["axes.trial.t_l", "before t_end", "trial.t_l=12"]}
ilc_metrics_key.yaml: {cmd: ilc, expect: ["metrics", "unknown key"]}
ilc_unknown_trial_key.yaml: {cmd: ilc, expect: ["base.trial.alpha", "unknown parameter"]}
sweep_with_ilc_trial.yaml: {expect: ["controllers[0].mass", "python -m afcjax.ilc", "trials:"]}
tune_ilc_trial.yaml: {cmd: tune, expect: ["mass", "fixed or ilc", "afcjax.ilc"]}
spectral_rational_waviness.yaml:
  expect: ["axes.disturbance.road.waviness", "waviness 2 only", "spectral_road: band"]
envelope_waviness.yaml:
  expect: ["base.disturbance.road.waviness", "envelope metrics use the rational road"]
spectral_road_unknown.yaml:
  expect: ["model.spectral_road", "band", "rational"]
spectral_road_unread.yaml:
  expect: ["model.spectral_road", "read by the spectral metrics only"]
hook_afc_without_kp.yaml:
  expect: ["gains.kp", "AFC around hook needs gains.kp > 0"]
spectral_road_envelope_only.yaml:
  expect: ["model.spectral_road", "read by the spectral metrics only", "always use the rational road"]
envelope_controller_waviness.yaml:
  expect: ["controllers[1].base.disturbance.road.waviness", "waviness 2 only", "2.5"]
envelope_samples_waviness.yaml:
  expect: ["samples.ranges.disturbance.road.waviness", "waviness 2 only"]
tune_spectral_road.yaml:
  cmd: tune
  expect: ["model.spectral_road", "linear-only sweeps"]
hook_afc_negative_kp.yaml:
  expect: ["controllers[0].base.gains.kp", "AFC around hook needs gains.kp > 0"]
front_unknown_objective.yaml: {cmd: tune, expect: ["front.objectives[1]", "tyre_load_rms", "spectral_tyre_load_rms"]}
front_one_objective.yaml: {cmd: tune, expect: ["front.objectives", "2 or 3"]}
front_unknown_key.yaml: {cmd: tune, expect: ["front.weigths", "did you mean 'weights'"]}
front_unknown_limit.yaml: {cmd: tune, expect: ["front.limits.spectral_force_rsm", "unknown key", "spectral_force_rms"]}
front_negative_limit.yaml: {cmd: tune, expect: ["front.limits.spectral_force_rms", "> 0", "-5"]}
front_liftoff_above_one.yaml: {cmd: tune, expect: ["front.limits.liftoff_probability", "(0, 1)"]}
front_weight_wrong_length.yaml: {cmd: tune, expect: ["front.weights[1]", "list of 2 weights"]}
front_weights_zero_count.yaml: {cmd: tune, expect: ["front.weights", "[2, 256]"]}
front_tunes_ka.yaml: {cmd: tune, expect: ["tune.ka", "only k_a k_p and k_a k_d act"]}
front_tunes_ilc_constant.yaml: {cmd: tune, expect: ["tune.A", "m^ fixed"]}
front_linear_without_bounds.yaml: {cmd: tune, expect: ["tune.kp.bounds", "no default bounds"]}
front_with_objective.yaml: {cmd: tune, expect: ["objective", "not both"]}
front_validate_unknown_axis.yaml: {cmd: tune, expect: ["front.validate.axes.vehicle.paylod", "did you mean 'vehicle.payload'"]}
front_bad_scale.yaml: {cmd: tune, expect: ["tune.kp.scale", "logarithmic", "log, linear"]}
front_sampled_loop.yaml: {cmd: tune, expect: ["loop", "sampled", "filtered or ideal"]}
yaml12_base60_is_a_string.yaml: {expect: ["base.disturbance.road.onset", "a number", "'1:40'"]}
yaml12_underscore_is_a_string.yaml: {expect: ["base.vehicle.payload", "a number", "'1_000'"]}
samples_switch.yaml: {expect: ["samples.ranges.tyre.unilateral", "switch", "values: [0, 1]"]}
two_ways_tau_and_bandwidth.yaml: {expect: ["axes.actuator.bandwidth", "sets actuator.tau", "axes.actuator.tau"]}
two_ways_dotted_and_nested.yaml: {expect: ["base.afc.mass0", "a second time", "give it once"]}
two_ways_mass0_and_ratio.yaml: {expect: ["axes.afc.mass0_ratio", "sets afc.mass0", "give one"]}
loop_on_pd.yaml: {expect: ["controllers[0].loop", "AFC's inner loop", "controller 'pd' has none"]}
tune_mass_on_pid.yaml: {cmd: tune, expect: ["mass", "AFC's mass law", "controller 'pid' has none"]}
threshold_ride_metric_on_bump_road.yaml: {expect: ["plot.threshold.metric", "'aw' is not in this run's results", "iso8608"]}
worst_ride_metric_on_bump_road.yaml: {expect: ["trajectories.worst.metric", "'vdv'", "ride metric"]}
threshold_linear_metric_not_asked.yaml: {expect: ["plot.threshold.metric", "'max_real_pole'", "listed under metrics"]}
ilc_threshold_not_in_summary.yaml: {cmd: ilc, expect: ["plot.threshold.metric", "'fa_peak'", "e_rms_best"]}
name_dotdot.yaml: {expect: ["name", "naming the results folder", "'..'"]}
capacity_without_f_max.yaml: {expect: ["plot.capacity", "actuator.f_max is not set"]}
tune_e_max_short_run.yaml: {cmd: tune, expect: ["objective.weights.e_max_after_2s", "measured after 2 s", "NaN"]}
front_mixed_objectives.yaml: {cmd: tune, expect: ["front.objectives[1]", "is not spectral", "all simulated"]}
front_simulated_without_ride.yaml: {cmd: tune, expect: ["front.objectives", "ride states", "iso8608"]}
front_simulated_spectral_limit.yaml: {cmd: tune, expect: ["front.limits.spectral_force_rms", "fa_rms"]}
front_simulated_tunes_ka.yaml: {cmd: tune, expect: ["tune.ka", "simulated front", "k_a k_p"]}
front_refine_without_ride.yaml: {cmd: tune, expect: ["front.refine", "ride states", "iso8608"]}
front_refine_steps_zero.yaml: {cmd: tune, expect: ["front.refine.steps", "[1, 200]", "got 0"]}
front_exchange_negative.yaml: {cmd: tune, expect: ["front.exchange", "[0, 20]", "got -1"]}
front_exchange_fraction.yaml: {cmd: tune, expect: ["front.exchange", "an integer", "1.5"]}
plot_stability_not_bool.yaml: {expect: ["plot.stability", "must be true or false", "'yes'"]}
missing_name.yaml: {expect: ["name:", "it is missing"]}
