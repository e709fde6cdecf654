"""Published strict-batch curves (IQ-Learn Figure 2, N = 1 / 3 / 7 / 10 / 15, as issue 12 quotes
them; None where the issue gives no number), shared by scripts/strict-batch-figure and
scripts/strict-batch-table. LunarLander's are on v2: the same dynamics with the wind off."""

SIZES = [1, 3, 7, 10, 15]

PUBLISHED = {
    "CartPole-v1": {"IQ-Learn χ²": [458, 485, 500, 500, 500], "EDM": [220, 450, 495, 500, 500],
                    "AVRIL": [380, 430, 410, 425, 500], "BC": [170, 300, 400, 450, 500],
                    "ValueDICE": [170, 360, 410, 470, 500]},
    "Acrobot-v1": {"IQ-Learn χ²": [-83, -75, None, None, None], "EDM": [-125, -75, None, None, None],
                   "AVRIL": [-300, -150, -95, -75, -75], "BC": [-160, -90, -75, None, None],
                   "ValueDICE": [-140, -110, -105, -75, -75]},
    "LunarLander-v3": {"IQ-Learn χ²": [127, 239, 285, 285, 285], "EDM": [0, 195, 240, 245, 250],
                       "AVRIL": [-120, 105, 200, 220, 230], "BC": [-50, 69, 243, 252, 260],
                       "ValueDICE": [-200, 135, 210, 230, 250]},
}

# (file stem of the results, env id)
ENVS = [("cartpole-v1", "CartPole-v1"), ("acrobot-v1", "Acrobot-v1"), ("lunarlander-v3", "LunarLander-v3")]
