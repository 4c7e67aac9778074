#!/usr/bin/env python3
"""Writes the sentence-T5-XXL text embedding table the published MotionStreamer model needs.

Usage:
  launch/write_embeddings.py --model PATH_OR_NAME --out t5xxl_embeddings.json \\
      [--prompts-file FILE] [PROMPT ...]

--model is the sentence-T5-XXL model folder (e.g. the release's `sentencet5-xxl/`) or its
Hugging Face name (downloaded by sentence-transformers). The table always holds the empty
prompt "" (the unconditional branch of classifier-free guidance), the generation node's idle
prompt and launch/run.sh's default prompts, plus the prompts given: one per argument and one per
non-empty line of --prompts-file. Kinema matches prompts byte for byte, so add every prompt you
will send. Format: model/README.md, "Text encoders".

Needs Python 3 with sentence-transformers (pip install sentence-transformers); nothing else in
Kinema does.
"""
import argparse
import json
import sys

# Always in the table: "" for classifier-free guidance, the node's idle prompt
# (generation.idle_prompt) and launch/run.sh's two default prompts.
ALWAYS = ["", "a person stands still", "a person walks forward", "a person turns left and waves"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", required=True, help="sentence-T5-XXL folder or name")
    parser.add_argument("--out", required=True, help="the table to write (JSON)")
    parser.add_argument("--prompts-file", help="more prompts, one a line")
    parser.add_argument("prompts", nargs="*", help="more prompts")
    args = parser.parse_args()

    prompts = list(ALWAYS)
    extra = list(args.prompts)
    if args.prompts_file:
        with open(args.prompts_file, encoding="utf-8") as f:
            extra += [line.rstrip("\r\n") for line in f if line.strip()]
    for prompt in extra:
        if prompt not in prompts:
            prompts.append(prompt)

    # Imported here so that --help works without it.
    from sentence_transformers import SentenceTransformer

    model = SentenceTransformer(args.model)
    vectors = model.encode(prompts)  # [len(prompts), 768]
    embeddings = {p: [float(x) for x in v.astype("float32")] for p, v in zip(prompts, vectors)}
    dim = len(vectors[0])
    table = {"format": "kinema-text-embeddings", "version": 1, "encoder": "sentence-t5-xxl",
             "dim": dim, "embeddings": embeddings}
    with open(args.out, "w", encoding="utf-8") as f:
        json.dump(table, f, ensure_ascii=False)
        f.write("\n")
    print(f"wrote {len(prompts)} prompts ({dim} values each) to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
