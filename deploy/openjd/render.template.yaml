# An Open Job Description job template (AWS Deadline Cloud and other OpenJD schedulers):
# one task per shard of a frame range, then one task that verifies and assembles them.
#
#   pip install openjd-cli
#   openjd check deploy/openjd/render.template.yaml
#   openjd run deploy/openjd/render.template.yaml --step Assemble --run-dependencies \
#       -p SceneFile=$PWD/scene.glb -p OutputDir=$PWD/out -p Frames=0..48 -p Shards=4 -p ShardIndices=0-3
#
# (`openjd run` runs the tasks here, one after another: a local rehearsal of what a
# scheduler runs in parallel. For Deadline Cloud, a job bundle is a directory holding this
# file as template.yaml: `deadline bundle submit DIR`.) `limner` must be on the workers'
# PATH, and OutputDir on storage they share.
# ShardIndices must list 0 .. Shards-1 (OpenJD ranges cannot compute it from Shards).
specificationVersion: jobtemplate-2023-09
name: limner render
parameterDefinitions:
  - name: SceneFile
    type: PATH
    objectType: FILE
    dataFlow: IN
    description: The .gltf or .glb file to render.
  - name: OutputDir
    type: PATH
    objectType: DIRECTORY
    dataFlow: OUT
    description: The render directory (frames and manifests), shared by all workers.
  - name: Frames
    type: STRING
    default: "0..48"
    description: "Frames: N, A..B (B excluded) or A..=B."
  - name: Fps
    type: STRING
    default: "24"
  - name: Size
    type: STRING
    default: 1280x720
  - name: Shards
    type: INT
    default: 4
    minValue: 1
  - name: ShardIndices
    type: STRING
    default: "0-3"
    description: The shard indices 0 .. Shards-1, as an OpenJD range.
steps:
  - name: Render
    parameterSpace:
      taskParameterDefinitions:
        - name: Shard
          type: INT
          range: "{{Param.ShardIndices}}"
    script:
      actions:
        onRun:
          command: limner
          args:
            - render
            - "{{Param.SceneFile}}"
            - --frames
            - "{{Param.Frames}}"
            - --fps
            - "{{Param.Fps}}"
            - --size
            - "{{Param.Size}}"
            - --shard
            - "{{Task.Param.Shard}}/{{Param.Shards}}"
            - --resume
            - -o
            - "{{Param.OutputDir}}"
  - name: Assemble
    dependencies:
      - dependsOn: Render
    script:
      actions:
        onRun:
          command: limner
          args:
            - assemble
            - "{{Param.OutputDir}}"
            - --check
            - -o
            - "{{Param.OutputDir}}/anim.gif"
