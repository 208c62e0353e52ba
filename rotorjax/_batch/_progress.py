"""A sweep's progress bar (`sweep(progress=...)`), over its members."""


def progress_bar(total: int, enabled: bool, name: str):
    from tqdm.auto import tqdm

    return tqdm(
        total=total, unit="member", desc=f"sweep {name}", disable=not enabled, smoothing=0.1
    )
