"""Builds the authors' PLEX training stages and evaluator inputs for the paper's Meta-World instance,
using their own entry points (PLEX.pretraining_EX.pretrain_EX, PLEX.pretraining_PL.pretrain_PL,
PLEX.finetuning.finetune) on the argument lists their scripts/exps_on_MW.py builds. Only three things
are swapped out: load_data (hdf5 on disk -> in-memory synthetic trajectories in their format),
get_robot_dims (a Meta-World env -> the dims it reports) and run_training (their loop -> the caller's
timed steps). Import this after the stand-ins and the PLEX checkout are on sys.path."""
import contextlib
import io
import json
import runpy
import sys
import tempfile
import time
from collections import OrderedDict
from pathlib import Path
from unittest import mock

import numpy as np
import torch

# numpy 1.24 removed np.long, the alias of int that PLEX.util.data uses (PLEX pins numpy<=1.23.5)
if "long" not in vars(np):
    np.long = int

import PLEX.finetuning
import PLEX.pretraining_EX
import PLEX.pretraining_PL
import PLEX.util.data as plex_data
import PLEX.util.misc as plex_misc
from PLEX.envs import environments

BATCH = 8
# What PLEX-Metaworld's Sawyer env reports through get_robot_dims for the 84x84 'corner' camera
# (the golden checkpoint's proprio_encoder / action_encoder shapes confirm 8 and 4).
OBS_DIMS, PROPRIO_DIM, ACT_DIM = (3, 84, 84), 8, 4
CAMERA = "corner"
TARGET_TASK = "metaworld/hand-insert-v2/--TARGET_ROBOT--/noise0/"  # the README's finetuning example
TRAJ_LEN = 200  # synthetic episode length: ~85% of sampled windows are full, as in long demos
TRAJS_PER_TASK = 100  # what their data generator writes per task; used where no max is given
EXPECTED_PARAMS = 16_639_405

STAGE_ENTRY = {"ex": (PLEX.pretraining_EX, "pretrain_EX"),
               "pl": (PLEX.pretraining_PL, "pretrain_PL"),
               "ft": (PLEX.finetuning, "finetune")}


class Uint8Frames:
    """A trajectory's frames as the uint8 HWC arrays Meta-World renders, converted by PLEX's own
    process_images (robomimic's rgb processor behind PLEX's resize hook) whenever sample_batch or the
    context sampler reads them. PLEX converts every frame once when it loads the hdf5 files; converting
    what a batch reads puts that conversion inside each training step."""

    def __init__(self, frames):
        self.frames = frames

    @property
    def shape(self):
        return (len(self.frames),) + OBS_DIMS

    def __getitem__(self, index):
        if isinstance(index, slice):
            return plex_data.process_images(self.frames[index])
        return plex_data.process_images(self.frames[index][None])[0]


class SyntheticMetaWorld:
    """Stands in for load_metaworld_data: trajectory dicts in its format (task_info, len, load_images,
    success, image, and unless video_only proprio, action, reward), all sharing one random episode."""

    def __init__(self, seed=0):
        rng = np.random.default_rng(seed)
        height_width_channels = OBS_DIMS[1:] + OBS_DIMS[:1]
        self.frames = rng.integers(0, 256, (TRAJ_LEN,) + height_width_channels, dtype=np.uint8)
        self.proprio = rng.standard_normal((TRAJ_LEN, PROPRIO_DIM))  # MuJoCo state, float64
        self.action = rng.uniform(-1.0, 1.0, (TRAJ_LEN, ACT_DIM)).astype(np.float32)
        self.native_reward = rng.uniform(0.0, 10.0, TRAJ_LEN)
        self.success = np.zeros(TRAJ_LEN, dtype=bool)
        self.success[-10:] = True  # reaches the goal and stays: 'first-success' contexts exist

    def load_data(self, log, data_dir, tasks, max_trajectories, **kwargs):
        video_only = kwargs.get("video_only", False)
        rewards = plex_misc.construct_rewards(self.native_reward, self.success, kwargs["reward_type"])
        if not video_only:
            # discount_cumsum reads the reward range the loader accumulates
            plex_data.MIN_REWARD = min(plex_data.MIN_REWARD, rewards.min())
            plex_data.MAX_REWARD = max(plex_data.MAX_REWARD, rewards.max())
        out = {}
        for task, max_traj in zip(tasks, max_trajectories):
            n = TRAJS_PER_TASK if max_traj is None else min(max_traj, TRAJS_PER_TASK)
            for _ in range(n):
                traj = {"task_info": task, "len": TRAJ_LEN, "load_images": plex_data.load_mw_images,
                        "success": self.success,
                        "image": {cam: Uint8Frames(self.frames) for cam in kwargs["camera_names"]}}
                if not video_only:
                    traj.update(proprio=self.proprio, action=self.action, reward=rewards)
                out.setdefault(task.name, []).append(traj)
        return out


def paper_cmdline(plex_repo, stage):
    """The argument list scripts/exps_on_MW.py passes to the stage's function, captured by running the
    script with that function replaced."""
    module, name = STAGE_ENTRY[stage]
    captured = []
    argv = ["exps_on_MW.py", "--training_stage", stage, "--target_task", TARGET_TASK]
    with mock.patch.object(module, name, captured.append), mock.patch.object(sys, "argv", argv):
        runpy.run_path(str(Path(plex_repo) / "scripts" / "exps_on_MW.py"), run_name="__main__")
    return captured[0]


def _set_flag(cmdline, flag, value):
    cmdline[cmdline.index(flag) + 1] = value


def _drop(cmdline, flag, n_values):
    i = cmdline.index(flag)
    del cmdline[i:i + 1 + n_values]


def adapt_cmdline(stage, cmdline, log_dir):
    # The script passes '--max_pretrain_trajectories', 100 as an int, which argparse cannot parse.
    out = [str(a) for a in cmdline]
    if stage == "ex":
        # pretrain_EX's parser lacks these two options, which the script passes to every stage, and
        # argparse rejects them; pretrain_EX sets bc_learning_mode and reward_type itself after parsing.
        _drop(out, "--bc_learning_mode", 0)
        _drop(out, "--reward_type", 1)
    _set_flag(out, "--device", "cpu")
    _set_flag(out, "--batch_size", str(BATCH))
    _set_flag(out, "--seed", "0")  # the script draws a random seed; fix it so runs sample alike
    _set_flag(out, "--log_dir", log_dir)
    if "--load_path" in out:  # PL/FT load the previous stage's checkpoint; weights do not change timing
        _drop(out, "--load_path", 1)
    return out


class Stage:
    """One stage as the authors' code sets it up: their trainer (AdamW, warm-up scheduler, loss
    weights, clipping), their model with their trainable-parameter selection, their batch sampler."""

    def __init__(self, plex_repo, stage, data):
        captured = {}

        def capture_run_training(trainer, model, num_steps, prefix, args, log, log_to_wandb, timer):
            captured.update(trainer=trainer, model=model, args=args)
            return {}

        module, entry = STAGE_ENTRY[stage]
        # a fresh process starts with an empty reward range
        plex_data.MIN_REWARD, plex_data.MAX_REWARD = np.inf, -np.inf
        self._log_dir = tempfile.TemporaryDirectory(prefix=f"plex_ref_{stage}_")
        self.cmdline = cmdline = adapt_cmdline(stage, paper_cmdline(plex_repo, stage), self._log_dir.name)
        with mock.patch.object(module, "load_data", data.load_data), \
                mock.patch.object(module, "run_training", capture_run_training), \
                mock.patch.object(plex_misc, "get_robot_dims", lambda *a: (OBS_DIMS, PROPRIO_DIM, ACT_DIM)), \
                contextlib.redirect_stdout(io.StringIO()):
            getattr(module, entry)(cmdline)
        self.trainer, self.model, self.args = captured["trainer"], captured["model"], captured["args"]
        assert self.args["obs_pred.K"] == self.args["inv_d_pred.K"] == 30 and self.args["batch_size"] == BATCH
        self.trainable = sum(p.numel() for g in self.trainer.optimizer.param_groups for p in g["params"])
        self.batch_ms = []
        sample = self.trainer.get_batch

        def timed_sample(*a):
            t0 = time.perf_counter()
            batch = sample(*a)
            self.batch_ms.append((time.perf_counter() - t0) * 1e3)
            return batch

        self.trainer.get_batch = timed_sample
        # Trainer.train_iteration puts the model in train mode once, before its steps
        self.trainer.model.train()

    def step(self):
        """One iteration of Trainer.train_iteration's loop: train_step (sample a batch, forward, their
        losses, zero_grad, backward, clip_grad_norm_ 0.25, AdamW step) then the scheduler step."""
        self.trainer.train_step()
        self.trainer.scheduler.step()

    def close(self):
        self._log_dir.cleanup()


class EvaluatorLoop:
    """The agent side of one iteration of PLEX.util.evaluators.evaluate_episode on the finetuned model:
    pad the action/reward histories, get_action_for_eval under no_grad, then take in the next
    observation (converted as MetaWorldEnv._format_obs does, appended to the histories as
    evaluate_episode does). env.step itself is left out. The histories start as they are once K
    observations have come in, so the window is full."""

    def __init__(self, stage, data):
        self.model = stage.model
        self.model.eval()  # evaluate_parallel does this before running episodes
        self.frames, self.proprio = data.frames, data.proprio
        self.discount, self.reward_type = stage.args["discount"], stage.args["reward_type"]
        k = self.model.history_len
        # get_success_rate_evaluator draws each episode's goal from a target-task demo this way
        get_context = plex_data.setup_context_sampler(stage.args["context_style"])
        context, valid = get_context(self._target_demo(data), 0, TRAJ_LEN)
        assert valid
        self.context = {CAMERA: torch.from_numpy(context[CAMERA]).reshape(1, *OBS_DIMS).to(dtype=torch.float32)}
        self.images = {CAMERA: torch.cat([self._observe_image(i) for i in range(k)])}
        # evaluate_episode appends float64 proprios without a cast, so its history is float64
        self.proprios = torch.from_numpy(self.proprio[:k])
        self.actions = torch.zeros((k - 1, ACT_DIM))
        self.rewards = torch.zeros(k - 1)
        self.target_return = torch.zeros((1, k))  # BC mode masks returns; the value is irrelevant
        self.timesteps = torch.arange(k).reshape(1, k)
        self.t = k - 1
        self.action_ms = []

    @staticmethod
    def _target_demo(data):
        task = plex_misc.TaskDescriptor(TARGET_TASK.replace("--TARGET_ROBOT--", "Sawyer"))
        return data.load_data(None, None, [task], [1], camera_names=[CAMERA], reward_type="sparse")[task.name][0]

    def _observe_image(self, t):
        image = environments.process_obs(self.frames[t % TRAJ_LEN], "rgb")
        return torch.from_numpy(image).to(dtype=torch.float32).reshape(1, *OBS_DIMS)

    def step(self):
        self.actions = torch.cat([self.actions, torch.zeros((1, ACT_DIM))], dim=0)
        self.rewards = torch.cat([self.rewards, torch.zeros(1)])
        t0 = time.perf_counter()
        with torch.no_grad():
            action = self.model.get_action_for_eval(self.context, self.images, self.proprios, self.actions,
                                                    self.rewards, self.target_return, self.timesteps)
        self.action_ms.append((time.perf_counter() - t0) * 1e3)
        self.actions[-1] = action
        action.cpu().numpy()  # what evaluate_episode hands to env.step
        reward = plex_misc.construct_rewards(np.array([0.0]), [False], self.reward_type)[0]
        self.t += 1
        self.images[CAMERA] = torch.cat([self.images[CAMERA], self._observe_image(self.t)], dim=0)
        proprio = torch.from_numpy(self.proprio[self.t % TRAJ_LEN]).reshape(1, PROPRIO_DIM)
        self.proprios = torch.cat([self.proprios, proprio], dim=0)
        self.rewards[-1] = reward
        pred_return = (self.target_return[0, -1] - reward) / self.discount
        self.target_return = torch.cat([self.target_return, pred_return.reshape(1, 1)], dim=1)
        self.timesteps = torch.cat([self.timesteps, torch.ones((1, 1), dtype=torch.long) * self.t], dim=1)


def param_count(model):
    return sum(p.numel() for p in model.parameters())


def check_state_dict(model, golden_path):
    """Differences between the model's state_dict and a real checkpoint's keys and shapes."""
    golden = json.loads(Path(golden_path).read_text(), object_pairs_hook=OrderedDict)
    ours = OrderedDict((k, list(v.shape)) for k, v in model.state_dict().items())
    return {
        "keys": len(golden),
        "missing": [k for k in golden if k not in ours],
        "unexpected": [k for k in ours if k not in golden],
        "shape_mismatches": [[k, ours[k], golden[k]] for k in golden if k in ours and ours[k] != golden[k]],
        "same_order": list(ours) == list(golden),
    }
