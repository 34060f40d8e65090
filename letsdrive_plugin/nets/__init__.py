"""The policy and value networks of LeTS-Drive (paper §IV-B): their architectures
(:mod:`.architectures`) and how their heads meet the search (:mod:`.heads`: the steering
classes, the 45-action prior, the value scale).  torch is imported only here and below."""
