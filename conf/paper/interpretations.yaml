# Readings this project makes where the paper is silent or unclear. Each names what the paper
# says, our reading, the alternative and the experiment (conf/experiment/<ablation>.yaml) that
# measures it (null: no experiment can), and `alternative_overrides`: the overrides that switch a
# run to the alternative, which `python -m repro.app.sensitivity RUN_DIR` reruns the run under (its
# sensitivity.json is what the report shows; no measured figure lives in this file).
# Claims in claims.yaml that rest on a reading list its id under `interpretations`.
interpretations:
  - id: baseline_kmeans_on_same_points
    topic: baseline
    paper_says: "The scores of this methodology are found to be better when compared to that in the [Maharani 2018]"
    source: "Sec. V-B; Tables III and IV, last column"
    our_reading: "the baseline silhouette is K-means (K = number of gestures) fitted on the same variance points as the GMM, scored with the same silhouette"
    alternative: "Maharani et al. 2018 reported accuracies (K-means 77.4 %, SVM 95.2 %), not silhouettes; the paper's baseline column may come from another pipeline or other data, so the comparison may not be like for like"
    ablation: ablation_baselines
    alternative_overrides: []
  - id: front_end_landmarks
    topic: front end
    paper_says: "the region-based segmentation algorithm is used ... processed using the histogram of gradient (HOG3D) algorithm"
    source: "Sec. III-B"
    our_reading: "21 MediaPipe-style hand landmarks per frame (synthetic, or MediaPipe on video), no HOG3D; the paper's 21 x 3 features only make sense on landmarks"
    alternative: "a segmentation + HOG3D front end whose output is turned into landmarks; not implemented here, so the effect is not measurable in this project (the detector backend is the closest knob)"
    ablation: null
    alternative_overrides: []
  - id: z_convention
    topic: z coordinate
    paper_says: "x, y, and z variances for 21 landmark points"
    source: "Sec. III-C"
    our_reading: "z is depth in the camera frame (RGB-D camera), so motion towards the camera (push) shows in z"
    alternative: "z relative to the wrist, as MediaPipe reports it, which hides motion along the optical axis"
    ablation: ablation_z
    alternative_overrides: [features.z_reference=wrist]
  - id: normalisation_zscore
    topic: normalisation
    paper_says: "The variance is normalized as per the training model"
    source: "Sec. III-D (testing step 3); Sec. II-C"
    our_reading: "z-score of each variance coordinate with the training points' mean and standard deviation, applied to test points"
    alternative: "no normalisation, log then z-score, or a robust (median / IQR) scale"
    ablation: ablation_normalisation
    alternative_overrides: [features.normalise=none]
  - id: component_mapping
    topic: component -> gesture mapping
    paper_says: "The highest probability of a landmark point means it belongs to that particular gesture"
    source: "Sec. III-C, Table I"
    our_reading: "components are mapped to gestures with the training labels by a one-to-one (Hungarian) assignment on the component x gesture contingency table"
    alternative: "each component takes its majority gesture (two components may then share a gesture, one gesture may get none)"
    ablation: ablation_mapping
    alternative_overrides: [model.mapping=majority]
  - id: vote_tie_rule
    topic: vote and its ties
    paper_says: "The decision is made based on the maximum probability for a particular gesture"
    source: "Sec. III-D (testing step 3), Table II"
    our_reading: "majority vote of the 21 landmarks' most responsible components; a tie goes to the gesture with the larger summed log-responsibility, then to the earlier gesture"
    alternative: "the gesture with the largest summed log-responsibility over the landmarks (never ties); the pure tie rule (earlier gesture) has no knob"
    ablation: ablation_voting
    alternative_overrides: [voting=sum_log_prob]
  - id: em_restarts
    topic: EM starts
    paper_says: "WHILE no convergence ... update mean, covariance and mixing weights (one run of EM; starts are not mentioned)"
    source: "Algorithm 1; Sec. IV"
    our_reading: "EM is started from k-means labels; with model.n_init > 1 several starts are fitted and the highest final mean log-likelihood is kept (every start's value is recorded, with the number that ended in a worse optimum)"
    alternative: "a single start, as the paper describes; on some data about 1 start in 5 ends in a worse optimum that loses a gesture"
    ablation: ablation_restarts
    alternative_overrides: [model.n_init=1]
  - id: realtime_range_reading
    topic: real-time accuracy range
    paper_says: "It achieved accuracy of 94-96% (i.e., out of 50 tests, the model accurately identified gestures 48 times)"
    source: "Sec. V-B, last paragraph"
    our_reading: "one experiment of 50 tests with 48 correct (96 %); the range's lower end (94 % = 47 of 50) is not explained by the count given, which we list as a paper inconsistency"
    alternative: "the range spans several sessions not reported (e.g. 47 and 48 of 50), and 48 of 50 is one of them"
    ablation: null
    alternative_overrides: []
  - id: training_efficacy_threshold
    topic: training accuracy
    paper_says: "The accuracy during training and real-time testing prove the efficacy of this methodology"
    source: "Abstract"
    our_reading: "the recognition accuracy of the 80 training videos (the same mapping and vote as for testing) of at least 90 %"
    alternative: "another threshold, or the training Silhouette score of Table III as the 'accuracy during training'"
    ablation: null
    alternative_overrides: []
  - id: clusters_appropriate
    topic: training clusters (Fig. 5)
    paper_says: "After training: the features now aligned each gesture data in appropriate clusters"
    source: "Fig. 5 (b)"
    our_reading: "the adjusted Rand index between the GMM's components and the gestures of the training landmark points is at least 0.5"
    alternative: "a video-level reading (each gesture's videos voted into their own component), or the silhouette of Table III"
    ablation: null
    alternative_overrides: []
  - id: modest_cost
    topic: computational cost
    paper_says: "This approach is based on classical machine learning algorithms that require only a modest computational cost"
    source: "Sec. VI (Conclusion)"
    our_reading: "recognition of one 5 s clip from its landmarks (features, GMM responsibilities, vote) within the clip's duration on a CPU"
    alternative: "training cost, or the whole chain with landmark detection (which the paper's own 0.33 s/frame puts at about 10 times the clip)"
    ablation: null
    alternative_overrides: []
