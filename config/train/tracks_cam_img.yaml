# Session 20's camera-image experiment (docs/results/session20/camera_image_rule.md): the camera
# branch in metres (tracks_cam_v5_frozen.yaml) reading the RGB image, where the simulator draws turn
# indicators and brake lights, instead of the label map: corpus v5img (docs/corpus.md). Not shipped.
base: tracks_cam_v5_frozen.yaml
train:
  train_data: datasets/corpus_v5img/train
  # v5img is one corpus: the recipe's second training corpus (v2) is left out
  extra_train_data: []
  val_data: datasets/corpus_v5img/val
  out_dir: runs/tracks_cam_img
