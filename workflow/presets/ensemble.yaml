# Ensemble preset: the default preset's N, rates and window in five independent realisations,
# enough to decide the event-count trend with mu and the undershoots (README: what one
# realisation resolves and what five add). The realisations after the first feed only the
# zoom windows at the zoom rate (extra_seeds: windows): their loading stops at p_z and they
# skip Fig. 6's extra rates. Every other key is the default's (config.yaml).
preset: ensemble
seeds: [2024, 7, 11, 13, 17]
extra_seeds: windows
