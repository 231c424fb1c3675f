silhouette_metric: euclidean
timing_repeats: 5
table2_videos: 4
people_silhouette: false
