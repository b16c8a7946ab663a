#!/usr/bin/env python3
"""Face-descriptor distances from Python dlib, an implementation independent of adverb's Rust
binding to Debian's libdlib: the same ResNet model and 5-point landmarks (PyPI's
face-recognition-models 0.3.0), the same 150 x 150 chip with 25 % padding (dlib's defaults, as
face_recognition uses them), at the face boxes OpenCV's Haar cascade finds (tests/fixtures/SOURCES.md lists
them; opencv-python gives the same), so only the descriptor pipeline is compared.

Writes tests/fixtures/faces/embedding-distances.csv: for every photo, its distance to the
descriptor of each enrolled photo (obama.jpg, biden.jpg).

    python3 tests/reference/face_embeddings.py           # (re)write the table
    python3 tests/reference/face_embeddings.py --check   # fail if the committed table differs

The models are found through the installed face_recognition_models package, or
$ADVERB_FACE_MODELS.
"""

import os
import sys
from pathlib import Path

import dlib
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "tests" / "fixtures" / "faces"
TABLE = FIXTURES / "embedding-distances.csv"

# (photo, Haar box x, y, w, h): the largest face OpenCV 4.6 finds (tests/fixtures/SOURCES.md).
PHOTOS = [
    ("obama.jpg", (342, 95, 300, 300)),
    ("biden.jpg", (433, 211, 314, 314)),
    ("obama2.jpg", (139, 243, 343, 343)),
    ("astronaut.png", (177, 66, 95, 95)),
    ("obama3.jpg", (630, 255, 331, 331)),
]
ENROLLED = [("obama", "obama.jpg"), ("biden", "biden.jpg")]


def models():
    env = os.environ.get("ADVERB_FACE_MODELS")
    if env:
        return Path(env)
    import face_recognition_models

    return Path(face_recognition_models.__file__).parent / "models"


def main():
    m = models()
    landmarks = dlib.shape_predictor(str(m / "shape_predictor_5_face_landmarks.dat"))
    network = dlib.face_recognition_model_v1(str(m / "dlib_face_recognition_resnet_model_v1.dat"))
    descriptors = {}
    for name, (x, y, w, h) in PHOTOS:
        image = dlib.load_rgb_image(str(FIXTURES / name))
        # dlib's rectangles include their right and bottom edges.
        shape = landmarks(image, dlib.rectangle(x, y, x + w - 1, y + h - 1))
        descriptors[name] = np.array(network.compute_face_descriptor(image, shape))
    lines = ["photo," + ",".join(person for person, _ in ENROLLED)]
    for name, _ in PHOTOS:
        d = [np.linalg.norm(descriptors[name] - descriptors[photo]) for _, photo in ENROLLED]
        lines.append(name + "," + ",".join(f"{x:.4f}" for x in d))
    text = "\n".join(lines) + "\n"
    if "--check" in sys.argv:
        committed = TABLE.read_text()
        if committed != text:
            sys.exit(f"{TABLE} differs from the reference:\n{text}\ncommitted:\n{committed}")
        print(f"{TABLE.relative_to(ROOT)}: as the reference computes it")
    else:
        TABLE.write_text(text)
        print(text, end="")


if __name__ == "__main__":
    main()
