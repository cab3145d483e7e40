# Shipped checkpoints. The node loads `default` when model.checkpoint is empty and serves the
# motion_only branch with `motion_only` (a registry model or a baseline name) when
# model.motion_only is empty.
default: crossmodal_tracks_cam_v5
motion_only: crossmodal_tracks_v5
models:
  crossmodal_tracks_cam_v5:
    file: crossmodal_tracks_cam_v5.pt
    card: crossmodal_tracks_cam_v5.md
    variant: full
    config: config/train/tracks_cam_v5_frozen.yaml
    sha256: a24b47f39623029f55ccfdda5140fd94fb3cf24196c8f7024fcf6f00f341e73d
  crossmodal_tracks_env_v5:
    file: crossmodal_tracks_env_v5.pt
    card: crossmodal_tracks_env_v5.md
    variant: full
    config: config/train/tracks_env_v5_frozen.yaml
    sha256: 9155ea49be41785daa86f14dcbbda80470d1e87468d415cbb217854c32cefbd7
  crossmodal_tracks_v5:
    file: crossmodal_tracks_v5.pt
    card: crossmodal_tracks_v5.md
    variant: trajectory_only
    config: config/train/tracks_v5_finetune.yaml
    sha256: 5a8a3e201a058f442f5d8e3afabc4f867551a0da33fd2c82c7d9affcb1e130e2
  crossmodal_tracks_env_v4:
    file: crossmodal_tracks_env_v4.pt
    card: crossmodal_tracks_env_v4.md
    variant: full
    config: config/train/tracks_env_v4_frozen.yaml
    sha256: 7e1525604e7d97646aac09cf23236f7900484e25262e558f7f282cbd15c8b634
  crossmodal_tracks_v4:
    file: crossmodal_tracks_v4.pt
    card: crossmodal_tracks_v4.md
    variant: trajectory_only
    config: config/train/tracks_v4_finetune.yaml
    sha256: b86d1bbdf69445dba88c5c2a14bc1b5558db568d9cc9e296dd66020156f5af06
  crossmodal_tracks_env_v23:
    file: crossmodal_tracks_env_v23.pt
    card: crossmodal_tracks_env_v23.md
    variant: full
    config: config/train/tracks_env_v23_frozen.yaml
    sha256: d12288575f170596532a4c6c7a954fc310db1c9ddd8816dc829e2d914d627b92
  crossmodal_tracks_v23:
    file: crossmodal_tracks_v23.pt
    card: crossmodal_tracks_v23.md
    variant: trajectory_only
    config: config/train/tracks_v23_scratch.yaml
    sha256: 88418ec976e782a4430530ea66cf2899bee30ee62d93e44ee492570405d35eb7
  crossmodal_tracks_env:
    file: crossmodal_tracks_env.pt
    card: crossmodal_tracks_env.md
    variant: full
    config: config/train/kalman_l0_frozen_tracks.yaml
    sha256: fc68d86b9247552d87715bed815a7c571aa1d6e9cb52d705bceff0a78eb902ba
  crossmodal_kalman_l0:
    file: crossmodal_kalman_l0.pt
    card: crossmodal_kalman_l0.md
    variant: full
    config: config/train/kalman_l0.yaml
    sha256: 69a626a648787b4da9a6ecc10809e4c210665f7e53243ec8c247e31f62ab52c0
  crossmodal_tracks_l0:
    file: crossmodal_tracks_l0.pt
    card: crossmodal_tracks_l0.md
    variant: trajectory_only
    config: config/train/tracks_l0_scratch.yaml
    sha256: 34f96aeabdd99c9036257d32b8641918a502b953b050702d5f792427db2b52f3
  crossmodal_tracks_env_v3:
    file: crossmodal_tracks_env_v3.pt
    card: crossmodal_tracks_env_v3.md
    variant: full
    config: config/train/tracks_env_v3_frozen.yaml
    sha256: f4261eba9ad6d588024df05cc62baa05719b57d308edeaa5d248a611d79f6c2c
  crossmodal_tracks_v3:
    file: crossmodal_tracks_v3.pt
    card: crossmodal_tracks_v3.md
    variant: trajectory_only
    config: config/train/tracks_v3_scratch.yaml
    sha256: b2e04cbea8755a3c585f3a14c2a520fb9fe51b1fea27fb14a4d31e20fcf9bbf2
  crossmodal_kalman:
    file: crossmodal_kalman.pt
    card: crossmodal_kalman.md
    variant: full
    config: config/train/kalman_cw.yaml
    sha256: 2039106743f4d4dcfb4c7c95b1b4cb9e55d447886818a3a95c0603dd10236ca1
  crossmodal_kalman_tracks:
    file: crossmodal_kalman_tracks.pt
    card: crossmodal_kalman_tracks.md
    variant: trajectory_only
    config: config/train/kalman_tracks_cw.yaml
    sha256: c9074d98f7a941096baa88a9d7786c8c0370fac3d2763d2f4b7881097eee807b
  crossmodal_smooth:
    file: crossmodal_smooth.pt
    card: crossmodal_smooth.md
    variant: full
    config: config/train/smooth.yaml
    sha256: 1d3e99b06f87e662c306b11d9975f11880f5600abeb760fa84dfecf6e8efd9e8
  crossmodal_tracks:
    file: crossmodal_tracks.pt
    card: crossmodal_tracks.md
    variant: trajectory_only
    config: config/train/smooth_tracks.yaml
    sha256: 0b92f3118833b34947a46c6473cef53e2bd494562a81baeb3a8f4afad1f71b4e
  crossmodal_compact:
    file: crossmodal_compact.pt
    card: crossmodal_compact.md
    variant: full
    config: config/train/compact.yaml
    sha256: 2f5f50710548719cb3eaf424c91bf5f15c37654f16492e7ea7935e99acc703fc
  # ETH/UCY pedestrians, trajectory_only, 8 obs / 12 pred at 0.4 s: one model per
  # leave-one-scene-out fold, trained on <scene>/train only, 3 000 steps (session 17; card: eth_ucy_8_12.md)
  eth_ucy_8_12_eth:
    file: eth_ucy_8_12_eth.pt
    card: eth_ucy_8_12.md
    variant: trajectory_only
    config: config/train/eth_ucy_fold_v2.yaml
    sha256: 0ef6d4fa3df8b1b47558e2ff7f9c56b388d1244802539851f952887e7efdb85b
  eth_ucy_8_12_hotel:
    file: eth_ucy_8_12_hotel.pt
    card: eth_ucy_8_12.md
    variant: trajectory_only
    config: config/train/eth_ucy_fold_v2.yaml
    sha256: a7aea0d7b332c94bb31d5cd0a6ce4ca80e49320e8e14ce2af53792d70aebe9ac
  eth_ucy_8_12_univ:
    file: eth_ucy_8_12_univ.pt
    card: eth_ucy_8_12.md
    variant: trajectory_only
    config: config/train/eth_ucy_fold_v2.yaml
    sha256: 59091f1d43a01254b8a21f49aa723ac18af513fc7e9e661f024df407970aece1
  eth_ucy_8_12_zara1:
    file: eth_ucy_8_12_zara1.pt
    card: eth_ucy_8_12.md
    variant: trajectory_only
    config: config/train/eth_ucy_fold_v2.yaml
    sha256: dc8b0508bbd4ba9ab2aeb4168c452e6b0bcef4777173de3f7414c547e367741a
  eth_ucy_8_12_zara2:
    file: eth_ucy_8_12_zara2.pt
    card: eth_ucy_8_12.md
    variant: trajectory_only
    config: config/train/eth_ucy_fold_v2.yaml
    sha256: 465996fa3be5e26dd7ff5ac4806c769b000fac0b1a8dd6c5ac9cee66430ff51a
