"""
Grids and obstacle shapes (planner/grid.hpp, planner/geometry.hpp)
"""
from __future__ import annotations
import collections.abc
import numpy
import numpy.typing
import typing
__all__: list[str] = ['BoxShape', 'CylinderShape', 'Grid', 'ImageShape', 'Shape', 'SphereShape', 'XFLOAT_SHIFT', 'estimate_plan_memory', 'mark_nodes', 'read_octomap', 'signed_distances']
class Grid:
    @staticmethod
    def from_box(dims: typing.SupportsInt | typing.SupportsIndex, lower: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"], upper: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"], spacing: typing.SupportsFloat | typing.SupportsIndex) -> Grid:
        """
        The node grid of a box; SettingError('spacing') when the spacing does not divide an extent.
        """
    def __repr__(self) -> str:
        ...
    @property
    def dims(self) -> int:
        ...
    @property
    def lower(self) -> typing.Annotated[list[float], "FixedSize(3)"]:
        ...
    @property
    def shape(self) -> tuple:
        ...
    @property
    def size(self) -> int:
        ...
    @property
    def spacing(self) -> float:
        ...
    @property
    def tie(self) -> float:
        """
        Distances within this of a threshold count as on it.
        """
    @property
    def upper(self) -> typing.Annotated[list[float], "FixedSize(3)"]:
        ...
class Shape:
    def __repr__(self) -> str:
        ...
    def signed_distance(self, point: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"]) -> float:
        ...
    @property
    def kind(self) -> str:
        ...
class BoxShape(Shape):
    def __init__(self, dims: typing.SupportsInt | typing.SupportsIndex, min: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"], max: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"]) -> None:
        ...
class SphereShape(Shape):
    def __init__(self, dims: typing.SupportsInt | typing.SupportsIndex, center: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"], radius: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class CylinderShape(Shape):
    def __init__(self, cx: typing.SupportsFloat | typing.SupportsIndex, cy: typing.SupportsFloat | typing.SupportsIndex, radius: typing.SupportsFloat | typing.SupportsIndex, z_min: typing.SupportsFloat | typing.SupportsIndex, z_max: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class ImageShape(Shape):
    def __init__(self, dims: typing.SupportsInt | typing.SupportsIndex, occupied: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], x_min: typing.SupportsFloat | typing.SupportsIndex, x_max: typing.SupportsFloat | typing.SupportsIndex, y_min: typing.SupportsFloat | typing.SupportsIndex, y_max: typing.SupportsFloat | typing.SupportsIndex, z_min: typing.SupportsFloat | typing.SupportsIndex = 0.0, z_max: typing.SupportsFloat | typing.SupportsIndex = 0.0, *, yaw: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> None:
        """
        An occupancy map: occupied[row, col] (row 0 at y = y_max; in 3-D extruded between z_min and z_max) or occupied[layer, row, col] (3-D; layer 0 at z = z_min). yaw (one layer): the map turned counterclockwise about (x_min, y_min), as a ROS map's origin yaw; the extent is the map's own, before the turn.
        """
def estimate_plan_memory(dims: typing.SupportsInt | typing.SupportsIndex, shape: typing.Annotated[collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], "FixedSize(3)"], multigrid: bool = False) -> float:
    """
    Rough peak memory in bytes of planning on a grid of this shape (nodes per axis, 3 entries), with the direct solver or with multigrid.
    """
def mark_nodes(grid: Grid, shapes: collections.abc.Sequence[Shape], inflation: typing.SupportsFloat | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.uint8]:
    """
    1 at every node within `inflation` of a shape (the planner's obstacle marking), flat in the grid's order.
    """
def read_octomap(path: str, max_voxels: typing.SupportsInt | typing.SupportsIndex = 100000000) -> dict:
    """
    An OctoMap .bt file as a dense voxel map at the tree's resolution: a dict of resolution, lower, upper (the bounding box of its known leaves), state[layer, row, col] (0 free, 1 occupied, 2 unknown; row 0 at y = upper, layer 0 at z = lower), occupied_leaves, free_leaves.
    """
def signed_distances(shapes: collections.abc.Sequence[Shape], points: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> numpy.typing.NDArray[numpy.float64]:
    """
    Smallest signed distance to the shapes at each point (+inf without shapes).
    """
XFLOAT_SHIFT: int = 256
