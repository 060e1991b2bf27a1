# The paper's training on KITTI raw (DevNet, ECCV 2022, and its released code): Eigen-Zhou
# split (Monodepth2's splits/eigen_zhou/train_files.txt, 39,810 triplets), 192x640, ResNet-18
# depth and pose encoders, 32 planes (the released num_bins), 20 epochs of batch 12, Adam 1e-4
# divided by 10 after 15 epochs. Every key not named here keeps the default listed in
# configs/train_synthetic.yaml. For several processes or machines, batch_size stays the
# global batch (12 splits over 2, 3, 4, 6 or 12 ranks); see README "Training on KITTI".
#
#   devo train --data KITTI_RAW --split eigen_zhou/train_files.txt --out runs/train_kitti \
#              --config configs/train_kitti_paper.yaml
data:
  kind: kitti_raw
model:
  planes: 32
  height: 192
  width: 640
  min_depth_m: 0.1
  max_depth_m: 100.0
optim:
  batch_size: 12
  epochs: 20
  lr: 0.0001
  lr_step_epochs: 15
  lr_gamma: 0.1
  seed: 256
  checkpoint_every: 500
