"""``Pipeline.reset()`` forgets the fit and who the player is, and picks the player up again."""

from __future__ import annotations

from bodypad.capture.backend import FrameSet
from bodypad.models.config import PadConfig
from bodypad.models.grid import VoxelGridSpec
from bodypad.pipeline.interpret import make_interpreter
from bodypad.pipeline.run import Pipeline
from bodypad.plugins import make_plugin_manager
from bodypad.synthetic import World


def test_reset_forgets_the_player_and_the_track_comes_back():
    world = World("man", motion="locomotion", size=(240, 180), seconds=3.2)
    lo, hi = world.play_volume
    cfg = PadConfig.model_validate({"carve": {"voxel_m": 0.04}})
    reg = make_plugin_manager()
    pipe = Pipeline(world.rig, cfg, reg, grid=VoxelGridSpec(lo=tuple(lo), hi=tuple(hi), voxel_m=0.04),
                    interpreter=make_interpreter(config=cfg, registry=reg), workers=1)
    try:
        def run(i):
            return pipe.process(FrameSet(index=i, t=i / world.fps, images=tuple(world.frame(i))))

        n = world.n_frames
        half = n - 15
        states = [run(i).fit.state for i in range(half)]
        assert states[-1] == "tracked", states[-10:]
        assert pipe.player_selector.tracked and pipe.player_selector.anchor is not None

        pipe.reset()
        assert not pipe.player_selector.tracked and pipe.player_selector.anchor is None
        assert not pipe.player_selector.sizes  # the player's usual size is learnt again too

        after = [run(i).fit.state for i in range(half, n)]
        assert after[-1] == "tracked", after
    finally:
        pipe.close()
