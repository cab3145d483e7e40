# Session 20's camera-image experiment, the control arm (docs/results/session20/camera_image_rule.md):
# tracks_cam_img.yaml on corpus v5lab, the same seeds rendered with the label map as the frontal
# static input (the shipped camera branch's input). Not shipped.
base: tracks_cam_img.yaml
train:
  train_data: datasets/corpus_v5lab/train
  val_data: datasets/corpus_v5lab/val
  out_dir: runs/tracks_cam_lab
