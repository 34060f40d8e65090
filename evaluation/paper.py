"""The paper's Tables I and II (Cai et al., RSS 2019), for reports that put ours beside theirs:
(collision rate, success rate, time-to-goal mean, its standard error, decelerations mean, its
standard error) per algorithm, in our planner names."""

TABLE_I = {  # training maps, ~1000 drives each
    "nh-porca": (0.171, 0.573, 37.2, 0.67, 24.6, 1.16),
    "joint-pomdp": (0.016, 0.774, 33.5, 0.51, 53.8, 2.04),
    "decoupled-pomdp": (0.005, 0.998, 43.2, 0.73, 38.8, 1.14),
    "lets-drive-imitation": (0.012, 0.946, 43.5, 0.96, 46.4, 0.89),
    "lets-drive": (0.002, 0.998, 29.6, 0.41, 18.2, 0.54),
}

TABLE_II = {  # the three test maps
    "Map 1": {"decoupled-pomdp": (0.003, 1.0, 44.5, 0.81, 41.6, 1.15),
              "lets-drive-imitation": (0.003, 0.99, 38.2, 0.78, 26.5, 0.85),
              "lets-drive": (0.001, 1.0, 28.2, 0.47, 15.7, 0.46)},
    "Map 2": {"decoupled-pomdp": (0.017, 0.98, 52.8, 1.10, 56.2, 1.57),
              "lets-drive-imitation": (0.005, 0.96, 44.8, 1.37, 32.8, 0.98),
              "lets-drive": (0.005, 1.0, 28.9, 0.65, 16.6, 0.51)},
    "Map 3": {"decoupled-pomdp": (0.002, 1.0, 36.5, 0.70, 32.2, 1.07),
              "lets-drive-imitation": (0.0, 0.94, 31.6, 0.64, 23.6, 0.86),
              "lets-drive": (0.0007, 0.99, 24.6, 0.50, 11.2, 0.40)},
}
