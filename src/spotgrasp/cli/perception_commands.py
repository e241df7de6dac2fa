"""The detector's commands: detect, train-detector and export-detector."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from spotgrasp.cli.common import (
    JsonOption,
    RecordOption,
    SeedOption,
    SpawnOption,
    UsageError,
    load_scene_option,
    progress_bar,
    recorder_option,
    run_command,
)
from spotgrasp.cli.dataset_commands import DatasetCameraOption, dataset_camera

app = typer.Typer()
DETECT_BACKENDS = ("torch", "onnx")


@app.command()
def detect(
    scene: Annotated[
        Path | None, typer.Option("--scene", help="Render a camera of this scene and detect.")
    ] = None,
    camera: Annotated[
        str, typer.Option("--camera", help="With --scene: wrist, spot_left or spot_right.")
    ] = "wrist",
    image: Annotated[
        Path | None, typer.Option("--image", help="Detect in this image file instead.")
    ] = None,
    model: Annotated[
        str | None,
        typer.Option(
            "--model",
            help="photo, wrist, spot, a .pt file, coco:FILE (torchvision's COCO SSDLite320 "
            "checkpoint, ssdlite320_mobilenet_v3_large_coco-a79551df.pth: its teddy bear reported "
            "as teddy_bear, cup as mug, its other classes under their COCO names, from score "
            "0.3), or with --backend onnx an exported .onnx file. Default: with --image, photo "
            "(the wrist network fine-tuned on real photographs, for a real camera's images); "
            "with --scene, the simulated camera's own model.",
        ),
    ] = None,
    backend: Annotated[
        str,
        typer.Option(
            "--backend",
            help="torch, or onnx: the --model .onnx file in onnxruntime (export-detector).",
        ),
    ] = "torch",
    score: Annotated[
        float | None,
        typer.Option(
            "--score",
            min=0.0,
            max=1.0,
            help="Minimum detection score (default: the model's own, chosen on its val split).",
        ),
    ] = None,
    search: Annotated[
        bool,
        typer.Option(
            "--search",
            help="Also detect in 3 x 3 tiles at twice the scale (far objects; 10x slower).",
        ),
    ] = False,
    out: Annotated[
        Path | None, typer.Option("--out", dir_okay=False, help="Write the image with boxes.")
    ] = None,
    record: RecordOption = None,
    spawn: SpawnOption = False,
    json_output: JsonOption = False,
    seed: SeedOption = None,
) -> None:
    """Detect objects in one camera of a scene (with the true boxes beside) or in an image."""

    def command() -> dict:
        from spotgrasp.sim.cameras import CAMERA_NAMES

        if (scene is None) == (image is None):
            raise UsageError("give exactly one of --scene FILE or --image FILE")
        if out is not None and out.exists():
            raise UsageError(f"--out: {out} exists; choose a new file name")
        if backend not in DETECT_BACKENDS:
            raise UsageError(
                f"--backend: expected one of {', '.join(DETECT_BACKENDS)}, got '{backend}'"
            )
        from spotgrasp.perception.detection.detect import detect_in_image, detect_in_scene
        from spotgrasp.perception.detection.detector import ONNX_SUFFIX, PHOTO_MODEL

        if (backend == "onnx") != (model is not None and model.endswith(ONNX_SUFFIX)):
            raise UsageError(
                "--backend onnx runs an exported --model FILE.onnx (see export-detector), "
                "--backend torch the others"
            )

        with recorder_option(record, spawn) as recorder:
            if image is not None:
                return detect_in_image(
                    image,
                    model=model or PHOTO_MODEL,
                    out=out,
                    recorder=recorder,
                    score_threshold=score,
                    search=search,
                )
            if camera not in CAMERA_NAMES:
                raise UsageError(
                    f"--camera: expected one of {', '.join(CAMERA_NAMES)}, got '{camera}'"
                )
            config = load_scene_option(scene, seed)
            return detect_in_scene(
                config,
                camera,
                model=model,
                out=out,
                recorder=recorder,
                score_threshold=score,
                search=search,
            )

    def render(result: dict) -> str:
        lines = [
            f"{result['camera']}: {len(result['detections'])} detections in "
            f"{result['latency_ms']:.0f} ms ({result['model']} model, {result['backend']})"
        ]
        lines += [
            f"  {d['label']} {d['score']:.2f} at {', '.join(f'{v:.0f}' for v in d['bbox_xyxy'])}"
            for d in result["detections"]
        ]
        lines += [
            f"  truth {t['name']} ({t['class']}): best IoU {t['best_iou']:.2f}"
            for t in result.get("truth", [])
        ]
        if "image" in result:
            lines.append(f"image: {result['image']}")
        return "\n".join(lines)

    run_command(command, json_output, render)


@app.command("train-detector")
def train_detector(
    dataset: Annotated[
        list[Path],
        typer.Option(
            "--dataset",
            metavar="DIR",
            help="VOC dataset folder; give it again to learn from several (splits joined).",
        ),
    ],
    camera: DatasetCameraOption = "wrist",
    out: Annotated[
        Path | None, typer.Option("--out", dir_okay=False, help="Weights file (weights/CAMERA.pt).")
    ] = None,
    epochs: Annotated[int, typer.Option("--epochs", min=1)] = 26,
    batch_size: Annotated[int, typer.Option("--batch-size", min=1)] = 16,
    lr: Annotated[float, typer.Option("--lr", min=0.0, help="Peak learning rate (AdamW).")] = 3e-3,
    preset: Annotated[
        str,
        typer.Option(
            "--preset", help="Augmentation: full, report (rotations and crops only) or none."
        ),
    ] = ("full"),
    seed: Annotated[int, typer.Option("--seed", min=0)] = 0,
    threads: Annotated[int | None, typer.Option("--threads", min=1)] = None,
    max_steps: Annotated[
        int | None, typer.Option("--max-steps", min=1, help="Steps per epoch (smoke runs).")
    ] = None,
    resume: Annotated[bool, typer.Option("--resume", help="Continue from the checkpoint.")] = False,
    init: Annotated[
        str | None,
        typer.Option(
            "--init",
            help="Fine-tune from these weights instead of scratch, of the kind their keys tell: "
            "ours (wrist, spot or a .pt file); torchvision's COCO SSDLite320 checkpoint (its "
            "network, 320x320 input, its background, teddy bear and cup kept); or an ImageNet "
            "MobileNetV3-Large one (its backbone: width 1.0, about twice as slow).",
        ),
    ] = None,
    eval_only: Annotated[
        bool, typer.Option("--eval-only", help="Only evaluate the weights on val.")
    ] = False,
    calibrate: Annotated[
        bool,
        typer.Option(
            "--calibrate",
            help="Evaluate the weights on val and make its operating point (best teddy_bear F2) "
            "the one they report boxes from: their sidecar's score_threshold.",
        ),
    ] = False,
    score_threshold: Annotated[
        float | None,
        typer.Option(
            "--score-threshold",
            min=0.0,
            max=1.0,
            help="With --calibrate: this operating point instead of val's best F2 one (which "
            "is recorded beside it).",
        ),
    ] = None,
    force: Annotated[
        bool, typer.Option("--force", help="Replace existing weights at --out.")
    ] = False,
    json_output: JsonOption = False,
) -> None:
    """Train an SSD-MobileNetV3 detector on VOC datasets, from scratch or from --init (best
    weights kept)."""

    def command() -> dict:
        from spotgrasp.perception.detection.presets import PRESETS

        kind = dataset_camera(camera)
        if preset not in PRESETS:
            raise UsageError(f"--preset: expected one of {', '.join(PRESETS)}, got '{preset}'")
        for folder in dataset:
            if not (folder / "ImageSets" / "Main").is_dir():
                raise UsageError(f"--dataset: {folder} is not a VOC dataset (no ImageSets/Main)")
        from spotgrasp.perception.detection.detector import WEIGHTS_DIR
        from spotgrasp.perception.detection.train import TrainConfig, resolve_init, train_detector

        if init is not None and resume:
            raise UsageError("--init starts a new schedule; --resume continues one: pick one")
        if calibrate and (init is not None or resume):
            raise UsageError(
                "--calibrate evaluates trained weights; it takes no --init or --resume"
            )
        if score_threshold is not None and not calibrate:
            raise UsageError("--score-threshold sets a calibrated operating point: add --calibrate")
        weights = out or WEIGHTS_DIR / f"{kind}.pt"
        if weights.exists() and not (force or resume or eval_only or calibrate):
            raise UsageError(f"--out: {weights} exists; pass --force to replace it")
        config = TrainConfig(
            datasets=tuple(dataset),
            camera=kind,
            out=weights,
            epochs=epochs,
            batch_size=batch_size,
            lr=lr,
            preset=preset,
            seed=seed,
            threads=threads,
            max_steps=max_steps,
            resume=resume,
            eval_only=eval_only,
            calibrate=calibrate,
            score_threshold=score_threshold,
            init=None if init is None else resolve_init(init),
        )
        with progress_bar(f"train {kind}") as advance:
            summary = train_detector(
                config,
                progress=lambda step, steps, losses: advance(
                    step, steps, f"loss {losses['loss']:.3f}" if "loss" in losses else ""
                ),
            )
        return summary

    def render(summary: dict) -> str:
        if "val" in summary:
            point = summary["val"]["operating_point"]
            text = f"{summary['weights']}: val mAP@0.5 {summary['val']['map50']:.3f}"
            if point is not None:
                text += f", best F2 point {point['score']:g} (recall {point['recall']:.3f})"
            if "sidecar" in summary:
                text += (
                    f"; score threshold {summary['score_threshold']:g} "
                    f"written to {summary['sidecar']}"
                )
            return text
        return (
            f"{summary['weights']}: best val teddy_bear AP@0.5 "
            f"{summary['best_val_teddy_ap50']:.3f}; sidecar {summary['sidecar']}, "
            f"curve {summary['curve']}"
        )

    run_command(command, json_output, render)


@app.command("export-detector")
def export_detector(
    model: Annotated[
        str,
        typer.Option(
            "--model", help="wrist, spot, a .pt file or coco:FILE (torchvision's COCO checkpoint)."
        ),
    ],
    out: Annotated[
        Path,
        typer.Option(
            "--out", dir_okay=False, help="The .onnx file; its labels file goes beside it."
        ),
    ],
    force: Annotated[
        bool, typer.Option("--force", help="Replace an earlier export at --out.")
    ] = False,
    json_output: JsonOption = False,
) -> None:
    """Export a trained detector as ONNX for a Jetson (jetson-inference's detectNet), checked
    against PyTorch in onnxruntime on the camera's sample dataset before it is written."""

    def command() -> dict:
        from spotgrasp.perception.detection.export import ExportCheckFailed, export_detector

        try:
            return export_detector(model, out, force=force)
        except ExportCheckFailed as error:
            typer.echo(f"error: the export failed its check: {error}", err=True)
            raise typer.Exit(code=1) from None

    def render(summary: dict) -> str:
        check, shape = summary["check"], summary["input"]["shape"]
        colour = "RGB, its luma read as the model's gray" if summary["grayscale"] else "RGB"
        return "\n".join(
            [
                f"{summary['weights']} -> {summary['onnx']} ({summary['bytes'] / 1e6:.1f} MB, "
                f"opset {summary['opset']}); labels {summary['labels']}",
                f"input_0 {' x '.join(map(str, shape))} in [-1, 1] ({colour}); scores "
                f"{' x '.join(map(str, summary['outputs']['scores']))}, boxes "
                f"{' x '.join(map(str, summary['outputs']['boxes']))}",
                f"checked on {check['images']} images of {check['dataset']}: the same "
                f"{check['detections']} detections at score {check['score_threshold']:g}; "
                f"outputs differ by <= {check['max_score_diff']:.1e} in score, "
                f"{check['max_box_diff_px']:.1e} px in box; median {check['torch_ms']:.0f} ms "
                f"PyTorch, {check['onnx_ms']:.0f} ms onnxruntime",
                f"on a Jetson: {summary['detectnet']}",
            ]
        )

    run_command(command, json_output, render)
