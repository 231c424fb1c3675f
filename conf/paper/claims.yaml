# Every number the paper states, with the rule a reproduction is judged by. `metric` is a key
# of results.json "metrics". Verdicts: reproduced / not reproduced / not applicable (metric
# absent, e.g. detection time needs the video path). Tolerances are ours, not the paper's:
# the paper reports no spread, so 0.05 silhouette is a judgement call (documented in README).
claims:
  - id: table3_silhouette_proposed
    statement: "Training Silhouette score of the GMM model is 0.6244"
    source: "Table III"
    metric: silhouette_train
    rule: within
    paper_value: 0.6244
    tolerance: 0.05
  - id: table3_silhouette_baseline
    statement: "Training Silhouette score of the baseline [Maharani 2018] is 0.6081"
    source: "Table III"
    metric: baseline_silhouette_train
    rule: within
    paper_value: 0.6081
    tolerance: 0.05
  - id: table3_proposed_beats_baseline
    statement: "The proposed model's training Silhouette score is better than the baseline's"
    source: "Table III, Sec. V-B"
    metric: silhouette_train
    rule: greater
    compare_to: baseline_silhouette_train
  - id: table4_silhouette_proposed
    statement: "Testing Silhouette score of the GMM model is 0.6337"
    source: "Table IV"
    metric: silhouette_test
    rule: within
    paper_value: 0.6337
    tolerance: 0.05
  - id: table4_silhouette_baseline
    statement: "Testing Silhouette score of the baseline [Maharani 2018] is 0.6101"
    source: "Table IV"
    metric: baseline_silhouette_test
    rule: within
    paper_value: 0.6101
    tolerance: 0.05
  - id: table4_proposed_beats_baseline
    statement: "The proposed model's testing Silhouette score is better than the baseline's"
    source: "Table IV, Sec. V-B"
    metric: silhouette_test
    rule: greater
    compare_to: baseline_silhouette_test
  - id: realtime_accuracy
    statement: "Real-time accuracy of 94-96 % over 50 persons (48 of 50 tests correct)"
    source: "Sec. V-B, last paragraph"
    metric: accuracy_people
    rule: interval_overlap
    paper_value: 0.96
    paper_interval: [0.8654, 0.9890]   # Wilson 95 % interval of 48/50
    note: "judged by overlap of 95 % Wilson intervals, since 50 tests cannot pin 94-96 %"
  - id: detection_time_per_frame
    statement: "Detection time of 0.33 s per frame (GeForce GT-710)"
    source: "Tables III and IV"
    metric: detection_time_s_per_frame
    rule: at_most
    paper_value: 0.33
    note: "measured by video.backend=mediapipe or by the detection probe (video.detection_probe, set by experiment=paper_tables): MediaPipe Hands.process per frame on this machine's CPU, no GPU (docs/video.md) -- another detector on other hardware than the paper's GT-710, so a pass says only that a CPU detector meets the 0.33 s budget; the marker backend does not report it"
  - id: train_videos
    statement: "80 training videos (20 per gesture x 4 gestures)"
    source: "Sec. V-B"
    metric: n_train_videos
    rule: equals
    paper_value: 80
  - id: train_points
    statement: "1680 x 3 training features (80 videos x 21 landmarks)"
    source: "Sec. V-B"
    metric: n_train_points
    rule: equals
    paper_value: 1680
  - id: test_videos
    statement: "8 testing videos (2 per gesture)"
    source: "Table IV"
    metric: n_test_videos
    rule: equals
    paper_value: 8
  - id: frames_per_video
    statement: "Each 5 s video is converted into 150 frames"
    source: "Sec. V-B"
    metric: n_frames
    rule: equals
    paper_value: 150
  - id: realtime_persons
    statement: "Real-time test with 50 different people"
    source: "Sec. V-B"
    metric: n_people_persons
    rule: equals
    paper_value: 50
