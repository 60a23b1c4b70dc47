def _unused(name):
    def fail(*_args, **_kwargs):
        raise NotImplementedError(f"metaworld.data.utils.{name} is not stood in for")
    return fail


get_mw_env = _unused("get_mw_env")
normalize_reward = _unused("normalize_reward")
