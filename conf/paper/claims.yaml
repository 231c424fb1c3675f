# Every claim the paper makes, with the rule a reproduction is judged by (texts of the rules:
# repro.claims.RULE_DOCS) and its evidence class (repro.claims.CLASS_DOCS):
#   measured            out-of-sample evidence, the only class counted in the summary
#   conditioning        an observation of the paper's world the multiverse conditions its worlds on
#                       (Table III; repro.multiverse), or a consequence of it: never counted
#   by_construction     set by the configuration (sizes; what the generator is programmed to do)
#   calibrated          set per run: a claim listed in data.calibrated_claims (data tuned to it)
#   not_comparable      other detector / hardware than the paper's
#   paper_inconsistency decided from the paper's own numbers
# `metric` is a key of results.json "metrics". Verdicts come from the distribution over
# replicates (seeds or imported tables), each replicate one experiment of the paper's size: a
# paper value is checked against that predictive distribution (`predictive`, `proportion`), a
# comparison by its paired effect per replicate (`greater`, with the paper's own margin from
# `margin_from`); Holm's adjustment over the measured claims' tests is shown beside each verdict.
# Below paper.min_replicates a measured claim is inconclusive. `interpretations` name readings in
# interpretations.yaml.
defaults:
  - interpretations
  - _self_

min_replicates: 5

claims:
  - id: table3_silhouette_proposed
    statement: "Training Silhouette score of the GMM model is 0.6244"
    heading: "Training silhouette of the GMM"
    source: "Table III"
    metric: silhouette_train
    rule: predictive
    evidence: conditioning
    paper_value: 0.6244
    interpretations: [front_end_landmarks, normalisation_zscore, z_convention]
  - id: table3_silhouette_baseline
    statement: "Training Silhouette score of the baseline [Maharani 2018] is 0.6081"
    heading: "Training silhouette of the K-means baseline"
    source: "Table III"
    metric: baseline_silhouette_train
    rule: predictive
    evidence: conditioning
    paper_value: 0.6081
    interpretations: [baseline_kmeans_on_same_points, front_end_landmarks, normalisation_zscore]
  - id: table3_proposed_beats_baseline
    statement: "The proposed model's training Silhouette score is better than the baseline's"
    heading: "GMM beats the baseline on training silhouette"
    source: "Table III, Sec. V-B"
    metric: silhouette_train
    rule: greater
    evidence: conditioning
    compare_to: baseline_silhouette_train
    margin_from: [table3_silhouette_proposed, table3_silhouette_baseline]
    note: "conditioning: the worlds are accepted by how plausible they make both Table III values, so the sign of their difference is not independent evidence"
    interpretations: [baseline_kmeans_on_same_points, normalisation_zscore]
  - id: table4_silhouette_proposed
    statement: "Testing Silhouette score of the GMM model is 0.6337"
    heading: "Testing silhouette of the GMM"
    source: "Table IV"
    metric: silhouette_test
    rule: predictive
    evidence: measured
    paper_value: 0.6337
    interpretations: [front_end_landmarks, normalisation_zscore, z_convention]
  - id: table4_silhouette_baseline
    statement: "Testing Silhouette score of the baseline [Maharani 2018] is 0.6101"
    heading: "Testing silhouette of the K-means baseline"
    source: "Table IV"
    metric: baseline_silhouette_test
    rule: predictive
    evidence: measured
    paper_value: 0.6101
    interpretations: [baseline_kmeans_on_same_points, front_end_landmarks, normalisation_zscore]
  - id: table4_proposed_beats_baseline
    statement: "The proposed model's testing Silhouette score is better than the baseline's"
    heading: "GMM beats the baseline on testing silhouette"
    source: "Table IV, Sec. V-B"
    metric: silhouette_test
    rule: greater
    evidence: measured
    compare_to: baseline_silhouette_test
    margin_from: [table4_silhouette_proposed, table4_silhouette_baseline]
    interpretations: [baseline_kmeans_on_same_points, normalisation_zscore]
  - id: test_silhouette_above_train
    statement: "The testing Silhouette score (0.6337) is above the training score (0.6244)"
    heading: "Testing silhouette above training silhouette"
    source: "Table IV vs Table III"
    metric: silhouette_test
    rule: greater
    evidence: measured
    compare_to: silhouette_train
    margin_from: [table4_silhouette_proposed, table3_silhouette_proposed]
    note: "paired within each replicate; on a calibrated preset the training side was tuned, the difference was not"
    interpretations: [normalisation_zscore]
  - id: realtime_accuracy
    statement: "Real-time accuracy of 94-96 % over 50 persons (48 of 50 tests correct)"
    heading: "Real-time accuracy over 50 people"
    source: "Sec. V-B, last paragraph"
    metric: accuracy_people
    rule: proportion
    evidence: measured
    paper_value: 0.96
    paper_interval: [0.8654, 0.9890]   # Wilson 95 % interval of 48/50
    paper_interval_kind: "Wilson 95 % of 48/50"
    paper_successes: 48
    paper_trials: 50
    successes_metric: accuracy_people_correct
    trials_metric: n_people_videos
    units_metric: n_people_persons
    note: "its level depends on the generator's person-variability knob: the multiverse (conf/multiverse/) varies it and conditions on Table III instead of tuning it (data=paper_calibrated tunes it: there this is a prediction at a tuned knob); each replicate is the paper's protocol by default, 50 people tested once (data.synth.splits.people_gestures_per_person=4 tests each person on every gesture), and the number of tests per person is a knob of the multiverse too"
    interpretations: [component_mapping, vote_tie_rule, front_end_landmarks]
  - id: detection_time_per_frame
    statement: "Detection time of 0.33 s per frame (GeForce GT-710)"
    heading: "Detection time per frame"
    source: "Tables III and IV"
    metric: detection_time_s_per_frame
    rule: at_most
    evidence: not_comparable
    paper_value: 0.33
    note: "measured by video.backend=mediapipe or by the detection probe (video.detection_probe, set by experiment=paper_tables): MediaPipe Hands.process per frame on this machine's CPU, no GPU (docs/video.md) -- another detector on other hardware than the paper's GT-710, so a pass says only that a CPU detector meets the 0.33 s budget; the marker backend does not report it"
  - id: realtime_arithmetic
    statement: "Gestures are recognised in real time from 5 s clips of 150 frames at 0.33 s per frame"
    heading: "Recognition keeps up with real time"
    source: "Abstract; Sec. III-D; Tables III and IV; Sec. V-B"
    rule: realtime_budget
    evidence: paper_inconsistency
    paper_numbers: {seconds_per_frame: 0.33, frames: 150, clip_seconds: 5.0}
    note: "the paper's own numbers: detection alone would take about ten times the clip's duration"
  - id: realtime_range_vs_count
    statement: "Real-time accuracy of 94-96 %, i.e. 48 of 50 tests correct"
    heading: "The 94-96 % range against 48 of 50"
    source: "Sec. V-B, last paragraph"
    rule: paper_rate_range
    evidence: paper_inconsistency
    paper_numbers: {range_low: 0.94, range_high: 0.96, successes: 48, trials: 50}
    interpretations: [realtime_range_reading]
  - id: training_accuracy
    statement: "The accuracy during training proves the efficacy of the methodology"
    heading: "Training accuracy is high"
    source: "Abstract"
    metric: accuracy_train
    rule: at_least
    evidence: measured
    paper_value: 0.9
    note: "the paper gives no training accuracy; 'prove the efficacy' read as at least 90 % of the 80 training videos recognised (mapping and vote as for testing), judged on the replicate mean"
    interpretations: [training_efficacy_threshold, component_mapping, vote_tie_rule]
  - id: fig5_training_clusters
    statement: "After training, the features aligned each gesture in appropriate clusters"
    heading: "Training gestures fall into their own clusters"
    source: "Fig. 5 (b)"
    metric: ari_train
    rule: at_least
    evidence: measured
    paper_value: 0.5
    note: "the paper shows a scatter plot, no number; 'appropriate clusters' read as an adjusted Rand index of at least 0.5 between the GMM's components and the gestures of the training landmark points, judged on the replicate mean"
    interpretations: [clusters_appropriate]
  - id: modest_computational_cost
    statement: "The approach requires only a modest computational cost"
    heading: "Modest computational cost"
    source: "Sec. VI (Conclusion)"
    metric: recognition_time_s_per_clip
    rule: at_most
    evidence: not_comparable
    paper_value: 5.0
    note: "no number in the paper; read as recognising one 5 s clip (features, GMM, vote; landmark detection excluded) in at most the clip's 5 s, measured on this machine's CPU, not the paper's hardware"
    interpretations: [modest_cost]
  - id: em_converges
    statement: "The EM updates of mean, covariance and mixing weights converge"
    heading: "EM converges"
    source: "Sec. IV (Theorem), Algorithm 1"
    metric: em_converged
    rule: all_true
    evidence: by_construction
    note: "EM's likelihood cannot decrease, so convergence within model.max_iter holds by construction; the theorem's 'accurate gesture distributions' is not guaranteed by EM (local optima: see the EM starts' log-likelihoods)"
    interpretations: [em_restarts]
  # Fig. 4 (training gestures): wave x-y, pick y, stack x-y-z, push z. Metrics
  # axis_share_train_<gesture>_<axis> (repro.evaluation.variance_axes.axis_share_metrics on the raw
  # variance features of the training videos). The synthetic generator is programmed with
  # these axes, so they hold by construction there and are evidence only on imported data.
  - id: fig4_wave_axes
    statement: "Wave: movement largely in x-y directions"
    heading: "Wave moves in x-y (training)"
    source: "Fig. 4 (a)"
    metric: axis_share_train
    rule: dominant_axes
    gesture: wave
    axes: [x, y]
    evidence: measured
    evidence_by_source: {synthetic: by_construction, landmarks: measured, video: measured}
    interpretations: [z_convention, front_end_landmarks]
  - id: fig4_pick_axes
    statement: "Pick: movement largely in y direction"
    heading: "Pick moves in y (training)"
    source: "Fig. 4 (c)"
    metric: axis_share_train
    rule: dominant_axes
    gesture: pick
    axes: [y]
    evidence: measured
    evidence_by_source: {synthetic: by_construction, landmarks: measured, video: measured}
    interpretations: [z_convention, front_end_landmarks]
  - id: fig4_stack_axes
    statement: "Stack: movement in all x-y-z directions"
    heading: "Stack moves in x-y-z (training)"
    source: "Fig. 4 (e)"
    metric: axis_share_train
    rule: dominant_axes
    gesture: stack
    axes: [x, y, z]
    evidence: measured
    evidence_by_source: {synthetic: by_construction, landmarks: measured, video: measured}
    interpretations: [z_convention, front_end_landmarks]
  - id: fig4_push_axes
    statement: "Push: movement largely in z direction"
    heading: "Push moves in z (training)"
    source: "Fig. 4 (g)"
    metric: axis_share_train
    rule: dominant_axes
    gesture: push
    axes: [z]
    evidence: measured
    evidence_by_source: {synthetic: by_construction, landmarks: measured, video: measured}
    interpretations: [z_convention, front_end_landmarks]
  # Fig. 6 (testing gestures) plots only x and y variances: axis_share_test_<gesture>_<axis>
  # renormalised over x and y.
  - id: fig6_pick_axes
    statement: "Pick (test): variance largely in y than x"
    heading: "Pick varies more in y than x (testing)"
    source: "Fig. 6 (a)"
    metric: axis_share_test
    rule: dominant_axes
    gesture: pick
    axes: [y]
    among: [x, y]
    evidence: measured
    evidence_by_source: {synthetic: by_construction, landmarks: measured, video: measured}
    interpretations: [front_end_landmarks]
  - id: fig6_wave_axes
    statement: "Wave (test): variance distributed in both x-y directions"
    heading: "Wave varies in x and y (testing)"
    source: "Fig. 6 (b)"
    metric: axis_share_test
    rule: dominant_axes
    gesture: wave
    axes: [x, y]
    among: [x, y]
    evidence: measured
    evidence_by_source: {synthetic: by_construction, landmarks: measured, video: measured}
    interpretations: [front_end_landmarks]
  - id: fig6_stack_axes
    statement: "Stack (test): variance follows a uniform pattern in x-y directions"
    heading: "Stack varies evenly in x-y (testing)"
    source: "Fig. 6 (c)"
    metric: axis_share_test
    rule: dominant_axes
    gesture: stack
    axes: [x, y]
    among: [x, y]
    evidence: measured
    evidence_by_source: {synthetic: by_construction, landmarks: measured, video: measured}
    interpretations: [front_end_landmarks]
  - id: fig6_push_axes
    statement: "Push (test): variance largely in y than x"
    heading: "Push varies more in y than x (testing)"
    source: "Fig. 6 (d)"
    metric: axis_share_test
    rule: dominant_axes
    gesture: push
    axes: [y]
    among: [x, y]
    evidence: measured
    evidence_by_source: {synthetic: by_construction, landmarks: measured, video: measured}
    interpretations: [front_end_landmarks]
  - id: robot_executes_tasks
    statement: "The robot manipulator accurately executed each task based on the identified gestures"
    heading: "The robot executes each recognised task"
    source: "Sec. V-B; Fig. 4 (b, d, f, h)"
    metric: task_success_rate
    rule: rate_at_least
    evidence: not_comparable
    paper_value: 1.0
    tolerance: 0.05
    successes_metric: task_success_count
    trials_metric: task_success_videos
    min_replicates: 1   # the trials are the robot episodes, pooled (not seeds)
    note: "arm simulated (robosuite Kinova Gen3, scripted skills: not the paper's robot, so not evidence), object pose from a noisy estimate (robot.perception); the paper gives no rate: 'accurately ... each task' read as >= 95 % (our tolerance)"
  - id: train_videos
    statement: "80 training videos (20 per gesture x 4 gestures)"
    heading: "80 training videos"
    source: "Sec. V-B"
    metric: n_train_videos
    rule: equals
    evidence: by_construction
    paper_value: 80
  - id: train_points
    statement: "1680 x 3 training features (80 videos x 21 landmarks)"
    heading: "1680 training points"
    source: "Sec. V-B"
    metric: n_train_points
    rule: equals
    evidence: by_construction
    paper_value: 1680
  - id: test_videos
    statement: "8 testing videos (2 per gesture)"
    heading: "8 testing videos"
    source: "Table IV"
    metric: n_test_videos
    rule: equals
    evidence: by_construction
    paper_value: 8
  - id: frames_per_video
    statement: "Each 5 s video is converted into 150 frames"
    heading: "150 frames per video"
    source: "Sec. V-B"
    metric: n_frames
    rule: equals
    evidence: by_construction
    paper_value: 150
  - id: realtime_persons
    statement: "Real-time test with 50 different people"
    heading: "50 people in the real-time test"
    source: "Sec. V-B"
    metric: n_people_persons
    rule: equals
    evidence: by_construction
    paper_value: 50
