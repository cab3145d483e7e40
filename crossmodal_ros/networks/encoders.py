"""External-feature encoders (paper §3.1 "Input Layer for External Features", supp. "Implementation").

- :class:`FlowCNN3D` (``CNN_3D``): optical flow ``O`` (B, T_obs-1, 2, H, W) -> ``f_T``
  (B, d_E, d_C_h, d_C_w). Four sets of [3D conv (kernel 5x5 in space, 3 in time, stride
  s x s x 1) - 1x1x1 conv]; strides (3, 3, 2, 2) as the supplementary; time is merged at the
  end by a learned 1x1 convolution over the stacked time slices.
- :class:`StaticCNN2D` (``CNN_2D``): static map ``S`` (B, C, H, W) -> ``f_S`` (same grid as
  ``f_T``); the same four sets in 2D. The output of the third set is the mid-level context
  ``Omega``.
- :class:`ExternalEncoder`: ``f_E = f_T + f_S`` and the per-agent look-ups: agent i takes the
  cell of the ``d_C`` grid under its raster position at the last observed step (``F``) and
  the cell of the third-block grid (``Omega``). With ``input_pool`` p > 1 both rasters are
  average-pooled p x p before the CNNs (p^2 fewer convolution operations; flow is divided
  by p so it stays a displacement in the pooled raster's pixels).

Grid look-up: a raster pixel (row, col) of an H x W raster maps to grid cell
(floor(row * h / H), floor(col * w / W)), clamped to the grid, as the paper's example
("an agent in the first 32x32 sub-region of a 256x256 image takes the (1,1)-th cell of an
8x8 grid"). Agents outside the raster take the nearest border cell.
"""

from __future__ import annotations

import torch
from torch import nn

from crossmodal_ros.core.model_inputs import BevConfig


def bev_metres_to_raster_px(xy_m: torch.Tensor, bev: BevConfig) -> tuple[torch.Tensor, torch.Tensor]:
    """Window-frame metres (..., 2) = (x forward, y left) -> BEV raster (row, col) in pixels
    (float). Row 0 is the far front (x = x_min + size * res), column 0 the left edge
    (y = +size * res / 2)."""
    x_max_m = bev.x_min_m + bev.size_px * bev.resolution_m
    y_left_m = bev.size_px * bev.resolution_m / 2.0
    row = (x_max_m - xy_m[..., 0]) / bev.resolution_m
    col = (y_left_m - xy_m[..., 1]) / bev.resolution_m
    return row, col


def frontal_px_to_raster_px(uv_px: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Frontal image pixels (..., 2) = (u right, v down) -> (row, col) = (v, u)."""
    return uv_px[..., 1], uv_px[..., 0]


def grid_cell_index(
    row_px: torch.Tensor, col_px: torch.Tensor, raster_hw: tuple[int, int], grid_hw: tuple[int, int]
) -> torch.Tensor:
    """Flat index (row-major) of the ``grid_hw`` cell under raster pixel (row, col)."""
    gh, gw = grid_hw
    r = torch.floor(row_px * (gh / raster_hw[0])).long().clamp(0, gh - 1)
    c = torch.floor(col_px * (gw / raster_hw[1])).long().clamp(0, gw - 1)
    return r * gw + c


def gather_cells(feature_map: torch.Tensor, flat_idx: torch.Tensor) -> torch.Tensor:
    """(B, C, h, w) features and (B, ...) flat cell indices -> (B, ..., C)."""
    b, c = feature_map.shape[:2]
    flat = feature_map.reshape(b, c, -1).transpose(1, 2)  # (B, hw, C)
    idx = flat_idx.reshape(b, -1, 1).expand(-1, -1, c)
    return torch.gather(flat, 1, idx).reshape(*flat_idx.shape, c)


def _check_channels(channels: tuple[int, ...], strides: tuple[int, ...]) -> None:
    if len(channels) != 4 or len(strides) != 4:
        raise ValueError(f"CNNs need 4 sets: got channels {channels}, strides {strides}")


class FlowCNN3D(nn.Module):
    """``CNN_3D`` over flow: (B, T, 2, H, W) px -> ``f_T`` (B, C_out, h, w)."""

    def __init__(self, num_steps: int, channels: tuple[int, ...], strides: tuple[int, ...], kernel: int = 5,
                 flow_scale_px: float = 4.0):
        super().__init__()
        _check_channels(channels, strides)
        self.flow_scale_px = float(flow_scale_px)
        layers: list[nn.Module] = []
        c_in = 2
        for i, (c, s) in enumerate(zip(channels, strides)):
            layers += [
                nn.Conv3d(c_in, c, kernel_size=(3, kernel, kernel), stride=(1, s, s), padding=(1, kernel // 2, kernel // 2)),
                nn.ReLU(inplace=True),
                nn.Conv3d(c, c, kernel_size=1),
                nn.ReLU(inplace=True),
            ]
            c_in = c
        self.blocks = nn.Sequential(*layers)
        # Merge the time slices into one: learned 1x1 conv over (C * T) stacked channels.
        self.merge_time = nn.Conv2d(channels[-1] * num_steps, channels[-1], kernel_size=1)

    def forward(self, flow_px: torch.Tensor) -> torch.Tensor:
        x = flow_px.permute(0, 2, 1, 3, 4) / self.flow_scale_px  # (B, 2, T, H, W)
        x = self.blocks(x)  # (B, C, T, h, w)
        b, c, t, h, w = x.shape
        return self.merge_time(x.reshape(b, c * t, h, w))


class StaticCNN2D(nn.Module):
    """``CNN_2D`` over the static map: (B, C_in, H, W) -> (``f_S`` (B, C_out, h, w),
    ``Omega`` (B, channels[2], h3, w3) from the third set)."""

    def __init__(self, in_channels: int, channels: tuple[int, ...], strides: tuple[int, ...], kernel: int = 5):
        super().__init__()
        _check_channels(channels, strides)
        self.sets = nn.ModuleList()
        c_in = in_channels
        for i, (c, s) in enumerate(zip(channels, strides)):
            last = i == len(channels) - 1
            mods: list[nn.Module] = [
                nn.Conv2d(c_in, c, kernel_size=kernel, stride=s, padding=kernel // 2),
                nn.ReLU(inplace=True),
                nn.Conv2d(c, c, kernel_size=1),
            ]
            if not last:
                mods.append(nn.ReLU(inplace=True))
            self.sets.append(nn.Sequential(*mods))
            c_in = c

    def forward(self, static: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        x = static
        omega = None
        for i, block in enumerate(self.sets):
            x = block(x)
            if i == 2:
                omega = x
        return x, omega


def mean_pool(x: torch.Tensor, p: int) -> torch.Tensor:
    """``avg_pool2d(x, p, ceil_mode=True)`` of (B, C, H, W): the mean of each p x p block (of the
    part inside the raster at a ragged edge). Where p divides H and W it is a depthwise strided
    convolution with weights 1 / p^2, the same means (exact for p = 2) at a third of
    ``avg_pool2d``'s time on this CPU (docs/performance.md, session 8)."""
    if x.shape[-2] % p or x.shape[-1] % p:
        return nn.functional.avg_pool2d(x, p, ceil_mode=True)
    c = x.shape[1]
    return nn.functional.conv2d(x, x.new_full((c, 1, p, p), 1.0 / (p * p)), stride=p, groups=c)


class ExternalEncoder(nn.Module):
    """``f_E = CNN_3D(O) + CNN_2D(S)`` and per-agent look-ups of ``F`` and ``Omega``."""

    def __init__(self, static_channels: int, num_flow_steps: int, channels: tuple[int, ...],
                 strides: tuple[int, ...], kernel: int, flow_scale_px: float, input_pool: int = 1):
        super().__init__()
        self.cnn3d = FlowCNN3D(num_flow_steps, channels, strides, kernel, flow_scale_px)
        self.cnn2d = StaticCNN2D(static_channels, channels, strides, kernel)
        self.omega_channels = channels[2]
        self.input_pool = int(input_pool)

    def forward(self, static: torch.Tensor, flow_px: torch.Tensor, row_px: torch.Tensor, col_px: torch.Tensor
                ) -> tuple[torch.Tensor, torch.Tensor]:
        """``row_px``/``col_px`` (B, K): raster position of every agent at its last observed
        step. Returns ``F`` (B, K, d_E) and ``Omega`` (B, K, channels[2])."""
        raster_hw = (static.shape[-2], static.shape[-1])
        if self.input_pool > 1:
            p = self.input_pool
            static = mean_pool(static, p)
            b, t, c, h, w = flow_px.shape
            flow_px = mean_pool(flow_px.reshape(b, t * c, h, w), p) / p
            flow_px = flow_px.reshape(b, t, c, *flow_px.shape[-2:])
        f_s, omega_map = self.cnn2d(static)
        f_t = self.cnn3d(flow_px)
        if f_t.shape[-2:] != f_s.shape[-2:]:
            raise ValueError(f"f_T grid {tuple(f_t.shape[-2:])} != f_S grid {tuple(f_s.shape[-2:])}")
        f_e = f_t + f_s
        cell_e = grid_cell_index(row_px, col_px, raster_hw, (f_e.shape[-2], f_e.shape[-1]))
        cell_o = grid_cell_index(row_px, col_px, raster_hw, (omega_map.shape[-2], omega_map.shape[-1]))
        return gather_cells(f_e, cell_e), gather_cells(omega_map, cell_o)
