/* The replay player's sweep: several runs of one scene, one for each value of
 * a parameter, and the slider that picks the run and keeps the time (one part
 * of the player: see replay.js).
 */

// A parameter's name: "_x" drawn as a subscript; read aloud without "_".
function writeName(node, name) {
  const [base, sub] = name.split(/_(.*)/s);
  node.append(base);
  if (sub) element("sub", {text: sub}, node);
}
const spoken = (name) => name.replace("_", "");

// The run slider, labelled with the parameter, its value shown beside it and
// told to screen readers, the description's sentence kept up.
class Sweep {
  constructor(player, after, description) {
    const parameter = this.parameter = player.data.parameter, id = `${description.id}-run`;
    this.player = player;
    this.row = element("div", {class: "dq8-replay-parameter", role: "group",
                               "aria-label": `Runs: ${spoken(parameter.name)}`});
    after.after(this.row);
    writeName(element("label", {for: id}, this.row), parameter.name);
    this.slider = element("input", {type: "range", id, min: "0", step: "1",
                                    max: String(parameter.values.length - 1),
                                    value: String(parameter.initial),
                                    class: "dq8-replay-run-slider"}, this.row);
    this.slider.addEventListener("input", () => player.setRun(Number(this.slider.value)));
    this.value = element("output", {for: id, class: "dq8-replay-run-value"}, this.row);
    this.sentence = description.querySelector(".dq8-replay-run");
  }

  text(index = this.player.run) {
    const parameter = this.parameter, unit = parameter.unit ? " " + parameter.unit : "";
    return `${spoken(parameter.name)} = ${parameter.labels[index]}${unit}`;
  }

  show(index) {
    const parameter = this.parameter, run = this.player.runs[index];
    this.slider.value = String(index);
    this.slider.setAttribute("aria-valuetext", this.text(index));
    this.value.textContent = "";
    writeName(this.value, parameter.name);
    this.value.append(this.text(index).slice(spoken(parameter.name).length));
    // The same sentence robots/replay.py writes for the first run.
    if (this.sentence) this.sentence.textContent =
      `Shown: ${this.text(index)}.` + (run.description ? ` ${run.description}` : "");
  }
}
