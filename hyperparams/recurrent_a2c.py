"""rl-zoo hyperparameters of the thesis agent A2C-LSTM (Table 2 ρ, Table 8 values).

    python train.py --algo recurrent_a2c --env ESSGG-v0

The Transformer variant is hyperparams/recurrent_a2c_transformer.py (pass it with --conf-file).
Values and the choices the thesis leaves open: :mod:`sb3_essgg.zoo.thesis`. Vision is the
frozen ResNet18 cached per pose (as in a2c.py); in a copy of this file pass
``vision="finetune"`` (the thesis, slow on a CPU) or ``vision="none"`` (graphs only).
"""

from sb3_essgg.zoo import thesis_hyperparams

hyperparams = {"ESSGG-v0": thesis_hyperparams("recurrent_a2c", "lstm")}
