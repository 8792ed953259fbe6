"""Render the curated sample media/room/diff_drive_polite_test_1.mp4: five wheeled robots play
test game 1 with the waiting script (docs/room.md, "With wheeled robots")."""

import numpy as np

from altruism_mj.games import room as R
from altruism_mj.games.room.testset import room_tests
from altruism_mj.play import play
from altruism_mj.render import render_frames, resample, write_mp4

config = R.RoomConfig(robot="diff_drive", timestep=0.002)
test = 1
played = play(R.RoomBatch, config, room_tests()[[test]], R.polite(1.0), record=True)
position, yaw = played.trace["position"], played.trace["yaw"]
keep = ~np.isnan(position[0, :, 0, 0])
env = R.RoomBatch(1, config)
qpos = np.tile(env.sim.model.qpos0, (int(keep.sum()), 1))
env.driver.write_pose(qpos, position[0, keep], yaw[0, keep])
frames = render_frames(env.sim.model, resample(played.time[keep], qpos, 30), "angled", 640, 480)
write_mp4(frames, "media/room/diff_drive_polite_test_1.mp4")
ranks, seconds = played.outcome["exit_rank"][0], played.time[keep][-1]
print(f"success {bool(played.success[0])}, exit ranks {ranks}, {seconds:.1f} s")
